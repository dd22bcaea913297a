// The roadmap tests' shared fixtures: the paper's steel plate library at test sizes, the U-hole
// world of Fig. 6 with its bounds and query, and the doorway world with its bounds, options and
// query. Each test keeps its own roadmap options where its budget differs.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "u_hole_world.h"

namespace deformd::planner::testing {

// The paper's steel plate with `samples` deformations of `neighbors` neighbours each, built once
// per test binary and size (building is the slow part).
inline const DeformationLibrary& PaperPlateLibrary(int samples, int neighbors) {
  static auto* libraries = new std::map<std::pair<int, int>, const DeformationLibrary*>();
  const DeformationLibrary*& library = (*libraries)[{samples, neighbors}];
  if (library == nullptr) {
    LibraryBuildOptions options;
    options.samples = samples;
    options.neighbors = neighbors;
    options.max_step_displacement = 0.005;
    library = new DeformationLibrary(BuildLibrary(MakeModel(PaperSteelPlate()), options));
  }
  return *library;
}

// The (x, z) profile in W of `model` (the plate) bent to d = 0.38 m, its foot at g.foot.
inline std::vector<Eigen::Vector2d> BentProfile(const ElasticModel& model,
                                                const UHoleGeometry& g = {}) {
  EquilibriumSolver solver(model);
  const EquilibriumResult r = solver.SolveCold(Eigen::VectorXd::Constant(1, 0.38));
  std::vector<Eigen::Vector2d> profile;
  for (const auto& p : model.ComputeShape(r.x).samples) {
    if (std::abs(p.y()) < 1e-9) profile.emplace_back(g.foot.x() + p.x(), g.foot.y() + p.z());
  }
  return profile;
}

// The U-hole world for `model`, in voxels of `resolution` m.
inline BoxWorld UHoleWorld(const ElasticModel& model, double resolution) {
  const UHoleGeometry g;
  return BoxWorld(UHoleBoxes(BentProfile(model, g), g), resolution);
}

inline PlacementBounds UHoleBounds() {
  PlacementBounds b;
  b.workspace = UHoleGeometry{}.workspace;
  b.origin = Box3(Eigen::Vector3d(-0.3, -0.25, 0.0), Eigen::Vector3d(-0.1, 0.25, 0.12));
  return b;
}

// The roadmap options of the U-hole tests: the scenario's N = `placements` and K = `neighbors`,
// two enhancement walks.
inline RoadmapOptions UHoleOptions(int placements = 60, int neighbors = 20) {
  RoadmapOptions o;
  o.placements_per_deformation = placements;
  o.neighbors = neighbors;
  o.enhancement_nodes = 2;
  o.walk_reflections = 3;
  o.walk_steps = 20;
  return o;
}

// The flat plate from one room of the U-hole world to the other.
inline PlanQuery UHoleQuery(std::size_t max_collision_checks) {
  PlanQuery q;
  q.start_m = Eigen::VectorXd::Constant(1, 0.5);
  q.start_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.25, -0.2, 0.1), Eigen::Vector3d::Zero());
  q.goal_m = Eigen::VectorXd::Constant(1, 0.5);
  q.goal_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.25, 0.2, 0.1), Eigen::Vector3d::Zero());
  q.budget.max_collision_checks = max_collision_checks;
  return q;
}

// The two walls of a low room whose halves a doorway joins (x = 0, |y| < 0.2).
inline std::vector<Box3> DoorwayWalls() {
  std::vector<Box3> boxes;
  boxes.emplace_back(Eigen::Vector3d(-0.01, -0.5, 0.0), Eigen::Vector3d(0.01, -0.2, 0.4));
  boxes.emplace_back(Eigen::Vector3d(-0.01, 0.2, 0.0), Eigen::Vector3d(0.01, 0.5, 0.4));
  return boxes;
}

inline PlacementBounds DoorwayBounds() {
  PlacementBounds b;
  b.workspace = Box3(Eigen::Vector3d(-1.0, -0.5, 0.0), Eigen::Vector3d(1.0, 0.5, 0.4));
  b.origin = Box3(Eigen::Vector3d(-1.0, -0.4, 0.05), Eigen::Vector3d(0.5, 0.4, 0.15));
  return b;
}

inline RoadmapOptions DoorwayOptions() {
  RoadmapOptions o;
  o.placements_per_deformation = 40;
  o.neighbors = 10;
  o.enhancement_nodes = 2;
  o.walk_reflections = 3;
  o.walk_steps = 20;
  return o;
}

// The flat plate from the left half through the doorway into the right half.
inline PlanQuery ThroughTheDoorway() {
  PlanQuery q;
  q.start_m = Eigen::VectorXd::Constant(1, 0.5);
  q.start_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.8, 0.0, 0.1), Eigen::Vector3d::Zero());
  q.goal_m = Eigen::VectorXd::Constant(1, 0.5);
  q.goal_X_WO = PoseFromXyzRpy(Eigen::Vector3d(0.1, -0.3, 0.1), Eigen::Vector3d::Zero());
  q.budget.max_collision_checks = 20000;
  q.budget.max_nodes = 1500;
  return q;
}

}  // namespace deformd::planner::testing
