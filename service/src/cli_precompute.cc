// deformctl precompute: builds (or grows) the deformation library of one object (DESIGN.md §4).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/cli.h"
#include "deformd/service/library_report.h"
#include "deformd/service/object_file.h"

namespace deformd::service {
namespace {

struct PrecomputeArgs {
  std::string object;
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

void RunPrecompute(const PrecomputeArgs& args) {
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
      "stable admissible deformations, verify edges between near ones, write FILE.dlib");
  cmd->add_option("--object", args->object, "Object file (deploy/objects/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "Library file to write (replaced atomically)")->required();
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
