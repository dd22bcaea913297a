// The scenario benchmark of the roadmap: per scenario and seed, the time to answer the
// scenario's query cold (library built from nothing), warm (library loaded, a fresh map and
// roadmap) and after a change of 1 % of the map's occupied voxels (re-plan on the kept roadmap).
// Counters per stage: <stage>_ms, <stage>_chk (collision checks), <stage>_runs.
// Report the median over seeds beside the paper: plate 22.7 min / 12,500 nodes, ship box
// 4 h 12 min / 33,600 nodes, pipe 14.2 min / 200 nodes.
// "Warm" is scenario_bench's definition: the library built by this binary with the scenario's
// options, saved and loaded back (never a cached file from another build), a fresh map checker,
// BVH cache and roadmap, the 20 s deadline scenario_bench gives; the time is Plan's alone.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "deformd/perception/collision_checker.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

std::string ScenarioPath(const std::string& name) {
  return std::string(DEFORMD_SOURCE_DIR) + "/deploy/scenarios/" + name + ".yaml";
}

// The scenario's library as scenario_bench has it: built now from nothing with the scenario's
// options (2 jobs; the result does not depend on them), saved to a temporary file and loaded back.
// Built once per scenario and process. A cached library from an earlier build of deformd would
// measure another library: its cache key covers the build options, not the solver's code.
const planner::DeformationLibrary& FreshLibrary(const Scenario& s) {
  static std::map<std::string, std::unique_ptr<planner::DeformationLibrary>> built;
  auto& slot = built[s.name];
  if (!slot) {
    auto model = planner::MakeModel(s.object);
    planner::LibraryBuildOptions build = s.library;
    build.jobs = 2;
    const planner::DeformationLibrary library = planner::BuildLibrary(model, build);
    const std::filesystem::path file =
        std::filesystem::temp_directory_path() /
        ("deformd-roadmap-bench-" + std::to_string(::getpid()) + "-" + s.name + ".dlib");
    library.Save(file.string());
    slot = std::make_unique<planner::DeformationLibrary>(
        planner::DeformationLibrary::Load(file.string(), model));
    std::filesystem::remove(file);
  }
  return *slot;
}

// scenario_bench's query: the scenario's, with its default 20 s deadline from now.
planner::PlanQuery BenchQuery(const Scenario& s) {
  planner::PlanQuery q = ScenarioQuery(s);
  q.budget.deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  return q;
}

// This thread's CPU time (s): on the shared 2-core machine the wall clock also counts other
// processes' work, the thread's CPU time much less so.
double ThreadSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Plan, with its wall-clock and CPU milliseconds as counters plan_ms and plan_cpu_ms.
planner::PlanResult TimedPlan(benchmark::State& state, planner::RoadmapPlanner& planner,
                              const planner::PlanQuery& query,
                              const planner::CollisionChecker& checker) {
  const double cpu0 = ThreadSeconds();
  planner::PlanResult r = planner.Plan(query, checker);
  state.counters["plan_cpu_ms"] = 1e3 * (ThreadSeconds() - cpu0);
  state.counters["plan_ms"] = 1e3 * r.stats.seconds;
  state.SetIterationTime(r.stats.seconds);
  return r;
}

void Report(benchmark::State& state, const planner::PlanResult& r) {
  state.counters["solved"] = r.solved() ? 1 : 0;
  state.counters["nodes"] = static_cast<double>(r.stats.nodes);
  state.counters["edges"] = static_cast<double>(r.stats.edges);
  state.counters["checks"] = static_cast<double>(r.stats.collision_checks);
  state.counters["map_checks"] = static_cast<double>(r.stats.map_checks);
  state.counters["deformations"] = r.stats.distinct_deformations;
  // Per stage: checks and milliseconds (query ends, growth, search, node and edge checks,
  // shortcut).
  const std::pair<const char*, const planner::PlanStage*> stages[] = {
      {"ends", &r.stats.query_ends},     {"grow", &r.stats.growth},
      {"search", &r.stats.search},       {"nodes", &r.stats.node_checks},
      {"edgechk", &r.stats.edge_checks}, {"short", &r.stats.shortcut}};
  for (const auto& [name, stage] : stages) {
    state.counters[std::string(name) + "_ms"] = 1e3 * stage->seconds;
    state.counters[std::string(name) + "_runs"] = static_cast<double>(stage->runs);
    if (stage->checks > 0)
      state.counters[std::string(name) + "_chk"] = static_cast<double>(stage->checks);
  }
}

// Cold: the library from nothing, the map, a new roadmap, the query.
void BM_Cold(benchmark::State& state, const std::string& name) {
  Scenario s = LoadScenario(ScenarioPath(name));
  s.seed = static_cast<std::uint64_t>(state.range(0));
  for (auto _ : state) {
    auto model = planner::MakeModel(s.object);
    planner::LibraryBuildOptions build = s.library;
    build.jobs = 2;
    const planner::DeformationLibrary library = planner::BuildLibrary(model, build);
    const auto world = BuildScenarioWorld(s);
    const perception::WorldCollisionChecker checker(world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    planner::RoadmapPlanner planner(library, s.bounds, s.roadmap, s.resolution, s.seed);
    const planner::PlanResult r = planner.Plan(BenchQuery(s), checker);
    Report(state, r);
  }
}

// Warm: the library in memory (loaded from its file), a fresh map checker, BVH cache and roadmap;
// the reported time is Plan's alone (manual time), as in scenario_bench.
void BM_Warm(benchmark::State& state, const std::string& name) {
  Scenario s = LoadScenario(ScenarioPath(name));
  s.seed = static_cast<std::uint64_t>(state.range(0));
  const planner::DeformationLibrary& library = FreshLibrary(s);
  const auto world = BuildScenarioWorld(s);
  for (auto _ : state) {
    const perception::WorldCollisionChecker checker(world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    planner::RoadmapPlanner planner(library, s.bounds, s.roadmap, s.resolution, s.seed);
    const planner::PlanResult r = TimedPlan(state, planner, BenchQuery(s), checker);
    Report(state, r);
  }
}

// Requery: the roadmap of a solved query, then the same query on the same map again (what a
// client that asks twice costs); nodes_added says how much the second query grew the roadmap.
void BM_Requery(benchmark::State& state, const std::string& name) {
  Scenario s = LoadScenario(ScenarioPath(name));
  s.seed = static_cast<std::uint64_t>(state.range(0));
  const planner::DeformationLibrary& library = FreshLibrary(s);
  const auto world = BuildScenarioWorld(s);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  for (auto _ : state) {
    planner::RoadmapPlanner planner(library, s.bounds, s.roadmap, s.resolution, s.seed);
    planner.Plan(BenchQuery(s), checker);
    const std::size_t nodes = planner.num_nodes(), edges = planner.num_edges();
    const planner::PlanResult r = TimedPlan(state, planner, BenchQuery(s), checker);
    Report(state, r);
    state.counters["nodes_added"] = static_cast<double>(planner.num_nodes() - nodes);
    state.counters["edges_added"] = static_cast<double>(planner.num_edges() - edges);
  }
}

// Re-plan: the roadmap of a solved query, then 1 % of the map's occupied voxels added (a box in a
// corner of the first room) and the same query again.
void BM_Replan(benchmark::State& state, const std::string& name) {
  Scenario s = LoadScenario(ScenarioPath(name));
  s.seed = static_cast<std::uint64_t>(state.range(0));
  const planner::DeformationLibrary& library = FreshLibrary(s);
  auto cache = std::make_shared<perception::ShapeBvhCache>();
  const auto world = BuildScenarioWorld(s);
  const double voxels = static_cast<double>(world->num_occupied_voxels());
  // A slab of about 1 % of the occupied voxels, one voxel thick, on the floor of the workspace's
  // -x,-y corner.
  const double area = 0.01 * voxels * s.resolution * s.resolution;
  const double side = std::sqrt(area);
  perception::Scene extra;
  perception::BoxObstacle slab;
  slab.size = Eigen::Vector3d(side, side, s.resolution * 0.9);
  slab.X_WB.translation() = s.bounds.workspace.min() +
                            Eigen::Vector3d(side / 2 + 0.001, side / 2 + 0.001, s.resolution / 2);
  extra.boxes.push_back(slab);
  const auto changed = BuildScenarioWorld(s, extra, world.get());
  state.counters["changed_voxels_pct"] =
      100.0 * std::abs(static_cast<double>(changed->num_occupied_voxels()) - voxels) / voxels;
  for (auto _ : state) {
    planner::RoadmapPlanner planner(library, s.bounds, s.roadmap, s.resolution, s.seed);
    const perception::WorldCollisionChecker before(world, cache);
    planner.Plan(BenchQuery(s), before);
    const perception::WorldCollisionChecker after(changed, cache);
    const double cpu0 = ThreadSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    planner.ApplyChange(changed->changed_region());
    const planner::PlanResult r = planner.Plan(BenchQuery(s), after);
    state.counters["plan_cpu_ms"] = 1e3 * (ThreadSeconds() - cpu0);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.counters["plan_ms"] = 1e3 * seconds;
    state.SetIterationTime(seconds);
    Report(state, r);
  }
}

// `cold`: also time the library built from nothing (minutes for the pipe: its cold figure is its
// library's build time, from deformctl precompute, plus its warm one).
// Cold is timed whole (real time); warm, replan and requery time only the query they measure.
void Register(const std::string& name, bool cold = true) {
  if (cold) {
    benchmark::RegisterBenchmark(("cold/" + name).c_str(), BM_Cold, name)
        ->DenseRange(1, 10)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  for (auto* b : {benchmark::RegisterBenchmark(("warm/" + name).c_str(), BM_Warm, name),
                  benchmark::RegisterBenchmark(("replan/" + name).c_str(), BM_Replan, name),
                  benchmark::RegisterBenchmark(("requery/" + name).c_str(), BM_Requery, name)}) {
    b->DenseRange(1, 10)->Iterations(1)->Unit(benchmark::kMillisecond)->UseManualTime();
  }
}

}  // namespace
}  // namespace deformd::service

int main(int argc, char** argv) {
  deformd::service::Register("plate-u-hole");
  deformd::service::Register("plate-hinges");
  deformd::service::Register("ship-box");
  deformd::service::Register("pipe-base", /*cold=*/false);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
