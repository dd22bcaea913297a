// Deformation library figures: build time and file size of each shipped object's library
// at its default sample count, with 1 and 2 jobs, and the time to load each library.
// Run: build/bench/library_bench [--benchmark_filter=...]; DEFORMD_LIBRARY_BENCH_SAMPLES=N
// overrides every object's sample count (for a quick look); DEFORMD_OBJECTS_DIR the objects folder;
// DEFORMD_LIBRARY_BENCH_LIBRARIES a folder of <object>.dlib files the load benchmark reads
// instead of building them.
#include <benchmark/benchmark.h>
#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/library_report.h"
#include "deformd/service/object_file.h"

namespace {

using deformd::planner::DeformationLibrary;
using deformd::planner::LibraryBuildOptions;

struct Object {
  std::string name;
  deformd::planner::ObjectSpec spec;
  std::shared_ptr<const deformd::planner::ElasticModel> model;
  int samples = 0;
  std::string library_path;  // written by the first build, read by the load benchmark.
};

std::vector<std::unique_ptr<Object>>& Objects() {
  static std::vector<std::unique_ptr<Object>> objects;
  return objects;
}

LibraryBuildOptions OptionsFor(const Object& o, int jobs) {
  LibraryBuildOptions options;
  options.samples = o.samples;
  options.jobs = jobs;
  return options;
}

void BM_BuildLibrary(benchmark::State& state, Object* o) {
  const int jobs = static_cast<int>(state.range(0));
  std::size_t deformations = 0, edges = 0, bytes = 0;
  // CPU seconds of the whole process (every worker thread): on a machine shared with other
  // builds the wall time says more about the load than about the library.
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    DeformationLibrary library = deformd::planner::BuildLibrary(o->model, OptionsFor(*o, jobs));
    state.PauseTiming();
    const std::string file = library.Serialize();
    deformations = library.num_deformations();
    edges = library.num_edges();
    bytes = file.size();
    if (o->library_path.empty()) {
      o->library_path =
          "/tmp/deformd-library-bench-" + std::to_string(::getpid()) + "-" + o->name + ".dlib";
      library.Save(o->library_path);
    }
    state.ResumeTiming();
  }
  state.counters["deformations"] = static_cast<double>(deformations);
  state.counters["edges"] = static_cast<double>(edges);
  state.counters["file_MiB"] = static_cast<double>(bytes) / 1048576.0;
  state.counters["samples"] = o->samples;
  state.counters["process_cpu_s"] = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
}

void BM_LoadLibrary(benchmark::State& state, Object* o) {
  // A library already built (deformctl precompute) saves building one here.
  if (const char* dir = std::getenv("DEFORMD_LIBRARY_BENCH_LIBRARIES"); dir != nullptr) {
    const std::string built = std::string(dir) + "/" + o->name + ".dlib";
    if (::access(built.c_str(), R_OK) == 0) o->library_path = built;
  }
  if (o->library_path.empty()) {
    o->library_path =
        "/tmp/deformd-library-bench-" + std::to_string(::getpid()) + "-" + o->name + ".dlib";
    deformd::planner::BuildLibrary(o->model, OptionsFor(*o, 2)).Save(o->library_path);
  }
  std::size_t deformations = 0;
  for (auto _ : state) {
    const DeformationLibrary library = DeformationLibrary::Load(o->library_path, o->model);
    deformations = library.num_deformations();
    benchmark::DoNotOptimize(deformations);
  }
  state.counters["deformations"] = static_cast<double>(deformations);
}

}  // namespace

int main(int argc, char** argv) {
  const char* dir_env = std::getenv("DEFORMD_OBJECTS_DIR");
  const std::string dir = dir_env ? dir_env : std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects";
  const char* samples_env = std::getenv("DEFORMD_LIBRARY_BENCH_SAMPLES");
  std::vector<std::string> files;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.substr(n.size() - 5) == ".yaml") files.push_back(n);
    }
    ::closedir(d);
  }
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) {
    auto o = std::make_unique<Object>();
    o->name = f.substr(0, f.size() - 5);
    o->spec = deformd::service::LoadObjectFile(dir + "/" + f);
    o->model = deformd::planner::MakeModel(o->spec);
    o->samples = samples_env ? std::atoi(samples_env)
                             : deformd::service::DefaultLibrarySamples(o->spec.type);
    Object* raw = o.get();
    Objects().push_back(std::move(o));
    benchmark::RegisterBenchmark(("BM_BuildLibrary/" + raw->name).c_str(), BM_BuildLibrary, raw)
        ->ArgName("jobs")
        ->Arg(1)
        ->Arg(2)
        ->Iterations(1)
        ->UseRealTime()
        ->Unit(benchmark::kSecond);
    benchmark::RegisterBenchmark(("BM_LoadLibrary/" + raw->name).c_str(), BM_LoadLibrary, raw)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&argc, argv);
  if (files.empty()) {
    std::fprintf(stderr, "library_bench: no object files in %s\n", dir.c_str());
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& o : Objects()) {
    if (o->library_path.rfind("/tmp/deformd-library-bench-", 0) == 0) {
      ::unlink(o->library_path.c_str());
    }
  }
  return 0;
}
