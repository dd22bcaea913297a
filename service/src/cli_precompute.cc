// deformctl precompute: builds (or grows) the deformation library of one object (DESIGN.md §4),
// or with --scenario the workspace roadmap over the scenario's placement bounds (DESIGN.md §5).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/workspace_roadmap.h"
#include "deformd/service/cli.h"
#include "deformd/service/config.h"
#include "deformd/service/library_report.h"
#include "deformd/service/object_file.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

struct PrecomputeArgs {
  std::string object;
  std::string scenario;
  std::string library;                       // --scenario: the library file (else cached or built).
  std::optional<std::size_t> nodes;          // --scenario: nodes to grow.
  std::optional<std::size_t> max_memory_mb;  // --scenario: the object's memory bound.
  std::string out;
  int samples = 0;
  int neighbors = 10;
  int jobs = 0;
  std::uint64_t seed = 1;
  double max_step_mm = 5.0;
  bool grow = false;
  bool no_edge_states = false;
  double edge_states_limit_mb = 256.0;
  bool json = false;
};

// Refuses an output folder that cannot take the file before spending minutes on the build.
void CheckWritableFolder(const std::string& out) {
  const std::size_t slash = out.find_last_of('/');
  const std::string folder =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : out.substr(0, slash));
  if (::access(folder.c_str(), W_OK) != 0) {
    throw std::runtime_error(
        "cannot write the library to '" + out + "': folder '" + folder + "' " +
        (::access(folder.c_str(), F_OK) != 0 ? "does not exist" : "is not writable"));
  }
}

// Drops the edges' stored walks when they would take more than the limit, and says so: a pipe
// library of 500 samples would otherwise write about half a gigabyte.
void KeepEdgeStatesWithinLimit(planner::DeformationLibrary& library, double limit_mb) {
  const std::size_t bytes = library.edge_state_bytes();
  if (bytes == 0 || static_cast<double>(bytes) <= limit_mb * 1024.0 * 1024.0) return;
  std::ostringstream note;
  note << std::fixed << std::setprecision(1) << "precompute: the edges' stored walks would take "
       << static_cast<double>(bytes) / (1024.0 * 1024.0) << " MiB, over --edge-states-limit-mb "
       << limit_mb
       << ": the library keeps none (a roadmap walks an edge again when it first uses it)\n";
  std::cerr << note.str();
  library.DropEdgeStates();
}

// The share of an object's memory bound its roadmap may hold in deformd serve (the rest is the
// validation cache's: an eighth, at most 16 MiB).
std::size_t RoadmapMemoryBytes(std::size_t max_memory_bytes) {
  constexpr std::size_t kCache = std::size_t{16} << 20;
  if (max_memory_bytes == 0) return 0;
  return max_memory_bytes - std::min(kCache, max_memory_bytes / 8);
}

// Prints the growth's progress at most twice a second (and the last round).
class GrowthProgressPrinter {
 public:
  explicit GrowthProgressPrinter(std::ostream& out) : out_(out) {}
  void operator()(const planner::WorkspaceGrowthProgress& p) {
    if (p.seconds < next_ && p.nodes < p.target_nodes) return;
    next_ = p.seconds + 0.5;
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << "precompute: round " << p.rounds << ", "
         << p.nodes << "/" << p.target_nodes << " nodes, " << p.edges << " edges, " << p.seconds
         << " s\n";
    out_ << line.str() << std::flush;
  }

 private:
  std::ostream& out_;
  double next_ = 0.0;
};

void RunPrecomputeWorkspace(const PrecomputeArgs& args) {
  const Scenario scenario = LoadScenario(args.scenario);
  const std::string out = !args.out.empty() ? args.out : scenario.name + ".workspace.roadmap";
  CheckWritableFolder(out);
  ScenarioLibrary lib = ObtainLibrary(
      scenario, args.library.empty() ? std::nullopt : std::optional<std::string>(args.library));
  planner::WorkspaceGrowth growth;
  // By default what one request's growth may add: enough for a cold roadmap's first query.
  growth.target_nodes =
      std::min(args.nodes.value_or(scenario.budget.max_new_nodes), scenario.budget.max_nodes);
  // The scenario's memory bound, else the one deformd serve gives an object by default.
  // --max-memory-mb, else the scenario's memory bound, else the one deformd serve gives an object
  // by default: serve evicts what a roadmap holds beyond its object's bound when it loads it.
  const std::size_t max_memory_bytes = args.max_memory_mb ? *args.max_memory_mb << 20
                                       : scenario.budget.max_memory_bytes > 0
                                           ? scenario.budget.max_memory_bytes
                                           : kDefaultMaxMemoryMb << 20;
  growth.max_memory_bytes = RoadmapMemoryBytes(max_memory_bytes);
  std::cerr << "precompute: workspace roadmap of " << scenario.name << " (" << lib.source << " "
            << lib.path << ", " << lib.library->num_deformations() << " deformations) at "
            << scenario.resolution << " m, no map: up to " << growth.target_nodes << " nodes";
  if (growth.max_memory_bytes > 0) {
    std::cerr << " within " << (growth.max_memory_bytes >> 20) << " MiB";
  }
  std::cerr << "\n";
  planner::RoadmapPlanner roadmap(*lib.library, scenario.bounds, scenario.roadmap,
                                  scenario.resolution, scenario.seed);
  GrowthProgressPrinter printer(std::cerr);
  const planner::WorkspaceGrowthSummary grown = planner::GrowWorkspaceRoadmap(
      roadmap, growth, [&printer](const planner::WorkspaceGrowthProgress& p) { printer(p); });
  const auto t0 = std::chrono::steady_clock::now();
  planner::SaveWorkspaceRoadmap(roadmap, *lib.library, out, scenario.file, grown.seconds);
  const double save_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(out, ec);
  std::ostringstream report;
  report << std::fixed << std::setprecision(2);
  if (args.json) {
    report << "{\"workspace_roadmap\": \"" << out << "\", \"scenario\": \"" << scenario.name
           << "\", \"nodes\": " << grown.nodes << ", \"edges\": " << grown.edges
           << ", \"free_nodes\": " << grown.free_nodes << ", \"free_edges\": " << grown.free_edges
           << ", \"broken_nodes\": " << grown.broken_nodes
           << ", \"broken_edges\": " << grown.broken_edges << ", \"rounds\": " << grown.rounds
           << ", \"nodes_evicted\": " << grown.nodes_evicted
           << ", \"memory_bytes\": " << grown.memory_bytes << ", \"file_bytes\": " << bytes
           << ", \"build_seconds\": " << grown.seconds << ", \"save_seconds\": " << save_seconds
           << "}\n";
  } else {
    report << "workspace roadmap " << out << " (grown with no map)\n"
           << "scenario     " << scenario.file << "\n"
           << "nodes        " << grown.nodes << " (" << grown.free_nodes << " free, "
           << grown.broken_nodes << " outside the workspace)\n"
           << "edges        " << grown.edges << " (" << grown.free_edges << " free, "
           << grown.broken_edges << " leave the workspace or cannot be walked)\n"
           << "rounds       " << grown.rounds << "\n";
    if (grown.nodes_evicted > 0) {
      report << "evicted      " << grown.nodes_evicted << " nodes to stay within max_memory_mb\n";
    }
    report << "memory       " << static_cast<double>(grown.memory_bytes) / (1 << 20) << " MiB\n"
           << "file         " << static_cast<double>(bytes) / (1 << 20) << " MiB\n"
           << "build        " << grown.seconds << " s (saved in " << save_seconds << " s)\n";
  }
  std::cout << report.str();
}

void RunPrecompute(const PrecomputeArgs& args) {
  if (!args.scenario.empty()) {
    if (!args.object.empty() || args.grow) {
      throw std::runtime_error(
          "--scenario grows a workspace roadmap; --object and --grow are for a library");
    }
    RunPrecomputeWorkspace(args);
    return;
  }
  if (args.object.empty()) {
    throw std::runtime_error("give --object (a library) or --scenario (a workspace roadmap)");
  }
  if (!args.library.empty() || args.nodes || args.max_memory_mb) {
    throw std::runtime_error(
        "--library, --nodes and --max-memory-mb are for --scenario (a workspace roadmap)");
  }
  if (args.out.empty()) throw std::runtime_error("--out is required with --object");
  CheckWritableFolder(args.out);
  if (args.grow && ::access(args.out.c_str(), F_OK) != 0) {
    throw std::runtime_error("--grow needs an existing library at '" + args.out + "'");
  }
  const planner::ObjectSpec spec = LoadObjectFile(args.object);
  const std::shared_ptr<const planner::ElasticModel> model = planner::MakeModel(spec);
  planner::LibraryBuildOptions options;
  options.samples = args.samples > 0 ? args.samples : DefaultLibrarySamples(spec.type);
  options.neighbors = args.neighbors;
  options.jobs = args.jobs > 0
                     ? args.jobs
                     : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  options.seed = args.seed;
  options.max_step_displacement = args.max_step_mm * 1e-3;
  options.keep_edge_states = !args.no_edge_states;

  std::cerr << "precompute: " << (args.grow ? "growing " : "building ") << args.out << " for "
            << spec.name << " (" << model->type() << "): " << options.samples
            << " constraint samples, " << options.neighbors << " neighbors, " << options.jobs
            << (options.jobs == 1 ? " job" : " jobs") << "\n";
  BuildProgressPrinter printer(std::cerr, ::isatty(STDERR_FILENO) != 0);
  auto progress = [&printer](const planner::LibraryBuildProgress& p) { printer(p); };
  planner::LibraryBuildSummary built;
  if (args.grow) {
    planner::DeformationLibrary library = planner::DeformationLibrary::Load(args.out, model);
    options.seed = library.build_options().seed;
    options.max_step_displacement = library.build_options().max_step_displacement;
    options.solver = library.build_options().solver;
    options.continuation = library.build_options().continuation;
    built = library.Grow(options, progress);
    printer.Finish();
    KeepEdgeStatesWithinLimit(library, args.edge_states_limit_mb);
    library.Save(args.out);
  } else {
    planner::DeformationLibrary library = planner::BuildLibrary(model, options, progress, &built);
    printer.Finish();
    KeepEdgeStatesWithinLimit(library, args.edge_states_limit_mb);
    library.Save(args.out);
  }
  LibraryReport report;
  report.path = args.out;
  report.info = planner::ReadLibraryInfo(args.out);  // what is on disk, checked whole.
  report.build_seconds = built.seconds;
  report.jobs = options.jobs;
  report.object_checked = true;
  if (args.json) {
    std::cout << LibraryReportJson(report);
  } else {
    if (args.grow) {
      std::cout << "added        " << built.kept << " deformations and " << built.edges_made
                << " edges from " << built.samples << " new samples\n";
    }
    PrintLibraryReport(report, std::cout);
  }
}

}  // namespace

void AddPrecomputeCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PrecomputeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "precompute",
      "Build the deformation library of an object: sample its constraints, minimise, keep the "
      "stable admissible deformations, verify edges between near ones, write FILE.dlib; or with "
      "--scenario grow the workspace roadmap over the scenario's placement bounds with no map");
  cmd->add_option("--object", args->object, "Object file (deploy/objects/*.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--scenario", args->scenario,
                  "Scenario file (deploy/scenarios/*.yaml): grow its workspace roadmap, every "
                  "node and edge checked in an empty world, for deformd serve's "
                  "workspace_roadmap")
      ->check(CLI::ExistingFile);
  cmd->add_option("--library", args->library,
                  "With --scenario: the deformation library file (default: the cached library "
                  "for the scenario's object, built when missing)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--nodes", args->nodes,
                  "With --scenario: nodes to grow (default: the scenario's max_new_nodes, at most "
                  "its max_nodes; the memory bound max_memory_mb holds too)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000000}));
  cmd->add_option("--max-memory-mb", args->max_memory_mb,
                  "With --scenario: the object's memory bound, as deformd serve's max_memory_mb "
                  "(default: the scenario's max_memory_mb, else serve's default of 128); the "
                  "roadmap keeps what serve leaves it (all but the validation cache's share)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 20));
  cmd->add_option("--out", args->out,
                  "File to write (replaced atomically); with --scenario default NAME.workspace."
                  "roadmap");
  cmd->add_option(
         "--samples", args->samples,
         "Constraint samples to minimise, each on every branch (default: per model, "
         "1100 for the bezier_plate, 1000 for the spline_plate, 500 for the pipe and the rod)")
      ->check(CLI::Range(1, 100000000));
  cmd->add_option("--neighbors", args->neighbors,
                  "K: nearest deformations by d_d tried for an edge (default 10)")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--jobs", args->jobs, "Worker threads (default: every core)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--seed", args->seed, "Scrambles the low-discrepancy sequence (default 1)");
  cmd->add_option("--max-step", args->max_step_mm,
                  "Largest surface move per continuation step along an edge, mm (default 5)")
      ->check(CLI::Range(0.001, 1000.0));
  cmd->add_flag("--grow", args->grow,
                "Add --samples more samples to the existing library at --out (same seed)");
  cmd->add_flag("--no-edge-states", args->no_edge_states,
                "Do not store the edges' intermediate equilibria (a much smaller file for a large "
                "object; a roadmap then solves them again the first time it uses an edge)");
  cmd->add_option("--edge-states-limit-mb", args->edge_states_limit_mb,
                  "Store the edges' intermediate equilibria only while they take at most this "
                  "many MiB (default 256; a 500-sample pipe library would need about 500)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  cmd->callback([args, &exit_code] {
    RunPrecompute(*args);
    exit_code = 0;
  });
}

}  // namespace deformd::service
