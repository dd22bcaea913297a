// Planning scenarios on disk (deploy/scenarios/*.yaml): the object, the obstacles (boxes and
// meshes, rasterised to an OctoMap at a stated resolution, or an OctoMap file such as a real
// scan), the clearance, the workspace, the start and the goal, and the planner's settings, as the
// paper's experiments (§5) describe them.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/roadmap/roadmap_planner.h"

namespace deformd::service {

struct ScenarioEnd {
  Eigen::VectorXd m;  // constraint values, in the object's units.
  planner::Pose X_WO = planner::Pose::Identity();
};

// A mesh obstacle as the file names it: the mesh file (resolved against the scenario's folder), its
// scale and its pose.
struct ScenarioMesh {
  std::string file;
  double scale = 1.0;
  planner::Pose X_WM = planner::Pose::Identity();
};

struct Scenario {
  std::string name;
  std::string description;
  std::string file;         // the scenario file it came from.
  std::string object_file;  // the object file, resolved against the scenario's folder.
  planner::ObjectSpec object;
  double resolution = 0.0;  // m, leaf size of the OctoMap the obstacles are rasterised into.
  // A map read from an OctoMap file (`map: {file: x.bt}`) instead of rasterised obstacles; its
  // resolution is `resolution`. Boxes and meshes, when given too, are added as static obstacles.
  std::optional<perception::OccupancyMap> map;
  std::string map_file;
  perception::Scene obstacles;  // meshes: filled by LoadScenario, empty after ReadScenario.
  std::vector<ScenarioMesh> mesh_files;
  // m: the least distance to anything occupied a plan keeps; unset: one voxel of the map.
  std::optional<double> clearance;
  // Space the map does not know is an obstacle (`unknown_space: occupied`, the default).
  bool unknown_is_occupied = true;
  // False for a scenario used only for serving (no start and goal given).
  bool has_query = true;
  planner::PlacementBounds bounds;
  ScenarioEnd start, goal;
  planner::RoadmapOptions roadmap;
  planner::LibraryBuildOptions library;
  // max_collision_checks, max_nodes (the roadmap's cap), max_new_nodes and max_new_edges (one
  // query's growth), max_memory_mb; no deadline.
  planner::WorkBudget budget;
  planner::MotionLimits limits;
  double sample_rate_hz = 50.0;
  std::uint64_t seed = 1;
};

// Reads and checks a scenario file. Unknown fields are refused, every field is checked. Mesh
// obstacles are named in `mesh_files`, not read (deformd serves with the scenario's object and
// settings, not its obstacles).
// @throws std::runtime_error naming the file and the field, e.g.
//   "scenario plate.yaml: field 'start.m': expected 1 value(s) for the bezier_plate, got 2".
Scenario ReadScenario(const std::string& path);

// ReadScenario, then every mesh file read into `obstacles.meshes` (deformd::scenario, which links
// assimp through deformd::mesh_file).
// @throws std::runtime_error as ReadScenario, and naming the mesh's field when a mesh file cannot
//   be read, e.g. "scenario s.yaml: field 'obstacles.meshes[0].file': cannot read the mesh ...".
Scenario LoadScenario(const std::string& path);

}  // namespace deformd::service
