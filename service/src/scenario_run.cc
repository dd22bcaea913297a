#include "deformd/service/scenario_run.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "deformd/perception/obstacle_region.h"
#include "deformd/planner/library/checksum.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::service {
namespace {

// What this build's solver answers for the object at three constraints (30, 50 and 70 % of every
// range): the bits of each cold equilibrium. A cached library is reused only by a build whose
// solver gives the same equilibria (a file's checksum says it is whole, not that this code made
// it); a few cold solves cost milliseconds, a library built by other code costs wrong edge checks.
std::uint64_t SolverFingerprint(const planner::ElasticModel& model) {
  planner::EquilibriumSolver solver(model);
  const auto& parameters = model.constraint_parameters();
  std::string bits;
  for (const double f : {0.3, 0.5, 0.7}) {
    Eigen::VectorXd m(static_cast<Eigen::Index>(parameters.size()));
    for (std::size_t i = 0; i < parameters.size(); ++i) {
      m[static_cast<Eigen::Index>(i)] =
          parameters[i].min + f * (parameters[i].max - parameters[i].min);
    }
    const planner::EquilibriumResult r = solver.SolveCold(m);
    bits.append(reinterpret_cast<const char*>(r.x.data()),
                static_cast<std::size_t>(r.x.size()) * sizeof(double));
    bits.append(r.converged() ? "c" : "n");
  }
  return planner::HashBytes(bits);
}

}  // namespace

std::string LibraryCacheFolder() {
  if (const char* dir = std::getenv("DEFORMD_CACHE_DIR"); dir && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) {
    return (std::filesystem::path(xdg) / "deformd").string();
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return (std::filesystem::path(home) / ".cache" / "deformd").string();
  }
  return ".deformd-cache";
}

ScenarioLibrary ObtainLibrary(const Scenario& scenario,
                              const std::optional<std::string>& library_path) {
  ScenarioLibrary out;
  out.model = planner::MakeModel(scenario.object);
  const auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  if (library_path) {
    out.library = std::make_unique<planner::DeformationLibrary>(
        planner::DeformationLibrary::Load(*library_path, out.model));
    out.source = "loaded";
    out.path = *library_path;
    out.seconds = seconds();
    return out;
  }
  // The cache key covers the object's parameters, every build option that changes the result, and
  // what this build's solver answers, and the file format (a library cached by an older deformd,
  // or one without its edges' states, is not reused).
  const planner::LibraryBuildOptions& o = scenario.library;
  std::ostringstream key;
  key << out.model->ParameterText() << "|samples=" << o.samples << "|neighbors=" << o.neighbors
      << "|seed=" << o.seed << "|step=" << std::setprecision(17) << o.max_step_displacement
      << "|solver=" << SolverFingerprint(*out.model)
      << "|format=" << planner::DeformationLibrary::kFormatVersion;
  std::ostringstream name;
  name << out.model->type() << "-" << std::hex << std::setw(16) << std::setfill('0')
       << planner::HashBytes(key.str()) << ".dlib";
  const std::filesystem::path file = std::filesystem::path(LibraryCacheFolder()) / name.str();
  out.path = file.string();
  std::error_code ec;
  if (std::filesystem::exists(file, ec)) {
    try {
      out.library = std::make_unique<planner::DeformationLibrary>(
          planner::DeformationLibrary::Load(out.path, out.model));
      out.source = "cached";
      out.seconds = seconds();
      return out;
    } catch (const std::exception&) {
      // A stale or damaged cache entry: rebuild it below.
    }
  }
  planner::LibraryBuildOptions build = o;
  build.jobs = 2;
  out.library =
      std::make_unique<planner::DeformationLibrary>(planner::BuildLibrary(out.model, build));
  out.source = "built";
  out.seconds = seconds();
  std::filesystem::create_directories(file.parent_path(), ec);
  try {
    out.library->Save(out.path);
  } catch (const std::exception&) {
    out.path.clear();  // an unwritable cache only costs the next run a rebuild.
  }
  return out;
}

perception::SnapshotOptions ClearanceOptions(std::optional<double> clearance,
                                             bool unknown_is_occupied, double check_step) {
  perception::SnapshotOptions o;
  o.unknown_is_occupied = unknown_is_occupied;
  if (clearance) {
    o.clearance = *clearance;
  } else {
    o.clearance_voxels = 1.0;
  }
  o.clearance_margin = o.clearance;
  o.clearance_margin_voxels = o.clearance_voxels;
  if (check_step > 0.0) {
    o.clearance_margin += check_step;
  } else {
    o.clearance_margin_voxels += 0.5;
  }
  return o;
}

perception::OccupancyMap ScenarioMap(const Scenario& scenario, const perception::Scene& extra) {
  if (scenario.map) return *scenario.map;
  perception::Scene scene = scenario.obstacles;
  scene.boxes.insert(scene.boxes.end(), extra.boxes.begin(), extra.boxes.end());
  scene.meshes.insert(scene.meshes.end(), extra.meshes.begin(), extra.meshes.end());
  const perception::SnapshotOptions options = ClearanceOptions(
      scenario.clearance, scenario.unknown_is_occupied, scenario.roadmap.check_step);
  const double res = scenario.resolution;
  const double reach = options.clearance_margin + options.clearance_margin_voxels * res + 2 * res;
  planner::Box3 known = scenario.bounds.workspace;
  known.min().array() -= reach;
  known.max().array() += reach;
  return perception::RasteriseScene(scene, res, known);
}

std::shared_ptr<const perception::WorldSnapshot> BuildScenarioWorld(
    const Scenario& scenario, const perception::Scene& extra,
    const perception::WorldSnapshot* previous) {
  const perception::SnapshotOptions options = ClearanceOptions(
      scenario.clearance, scenario.unknown_is_occupied, scenario.roadmap.check_step);
  if (scenario.map) {
    // A scan: the scenario's boxes and meshes are static obstacles beside it.
    perception::Scene scene = scenario.obstacles;
    scene.boxes.insert(scene.boxes.end(), extra.boxes.begin(), extra.boxes.end());
    scene.meshes.insert(scene.meshes.end(), extra.meshes.begin(), extra.meshes.end());
    return perception::WorldSnapshot::Build(*scenario.map, std::move(scene), options, previous);
  }
  return perception::WorldSnapshot::Build(ScenarioMap(scenario, extra), perception::Scene{},
                                          options, previous);
}

planner::PlanQuery ScenarioQuery(const Scenario& scenario) {
  planner::PlanQuery q;
  q.start_m = scenario.start.m;
  q.start_X_WO = scenario.start.X_WO;
  q.goal_m = scenario.goal.m;
  q.goal_X_WO = scenario.goal.X_WO;
  q.budget = scenario.budget;
  return q;
}

planner::ChangeReport ApplyToWorkspaceRoadmap(planner::RoadmapPlanner& roadmap,
                                              const perception::WorldSnapshot& world) {
  // Items lie inside the workspace; their cells reach a check step beyond it.
  const planner::Box3& w = roadmap.bounds().workspace;
  const Eigen::Vector3d grow =
      Eigen::Vector3d::Constant(roadmap.check_step() + 2 * world.resolution());
  planner::ChangedRegion region = perception::ChangeFromEmptyWorld(
      world, planner::Box3(w.min() - grow, w.max() + grow), roadmap.map_version());
  // Every item whose cells meet an obstacle box re-opens (a region without sides): the cells
  // decide alone, as the items' configurations tested voxel by voxel would cost more than the
  // checks they save when the map reaches most of the workspace.
  region.sided = false;
  region.filled.clear();
  return roadmap.ApplyChange(region);
}

}  // namespace deformd::service
