// What `deformctl plan-offline`, the scenario tests and the roadmap benchmark share: a scenario's
// model, its library (given, cached or built), its rasterised world, and one planning run.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/scenario_file.h"

namespace deformd::service {

struct ScenarioLibrary {
  std::shared_ptr<const planner::ElasticModel> model;
  std::unique_ptr<planner::DeformationLibrary> library;
  std::string source;  // "loaded", "cached" or "built".
  std::string path;    // the file it came from or was saved to.
  double seconds = 0.0;
};

// The folder cached libraries live in: $DEFORMD_CACHE_DIR, else $XDG_CACHE_HOME/deformd, else
// $HOME/.cache/deformd, else ./.deformd-cache.
std::string LibraryCacheFolder();

// The library for the scenario's object: loaded from `library_path` when given (@throws
// std::runtime_error when it does not load), else the cached file for this object and these build
// options when it loads, else built now and saved to the cache.
ScenarioLibrary ObtainLibrary(const Scenario& scenario,
                              const std::optional<std::string>& library_path);

// The snapshot options that make a checker keep `clearance` (m; unset: one voxel of the map) at
// every configuration of motions checked at steps of `check_step` (m; 0: half a voxel, the
// roadmap's default): occupied voxels dilated by clearance plus one step, so that the validator's
// bound between two checked states, (d_i + d_j - step) / 2, holds the clearance too.
perception::SnapshotOptions ClearanceOptions(std::optional<double> clearance,
                                             bool unknown_is_occupied, double check_step);

// The scenario's map: its OctoMap file, or its obstacles (and `extra`) rasterised at its
// resolution with the space around the workspace (as far as its clearance reaches, and a voxel)
// marked free, as a sensor marks what it sees. What deformctl publish-map --scenario sends.
perception::OccupancyMap ScenarioMap(const Scenario& scenario, const perception::Scene& extra = {});

// The scenario's map as a world snapshot (version 1) with its clearance and unknown space: its
// OctoMap file, or its obstacles rasterised into an OctoMap at its resolution with the space
// around the workspace marked free (as a sensor marks what it sees), optionally with `extra`
// boxes added to the scene.
std::shared_ptr<const perception::WorldSnapshot> BuildScenarioWorld(
    const Scenario& scenario, const perception::Scene& extra = {},
    const perception::WorldSnapshot* previous = nullptr);

planner::PlanQuery ScenarioQuery(const Scenario& scenario);

// Applies `world` to a workspace roadmap (grown with no map) as a change from the empty map: every
// item that may meet what the world counts as an obstacle (occupied, unknown when counted so,
// static obstacles) within the roadmap's workspace re-opens, to be checked when a search asks.
// @pre the roadmap's resolution is the world's.
planner::ChangeReport ApplyToWorkspaceRoadmap(planner::RoadmapPlanner& roadmap,
                                              const perception::WorldSnapshot& world);

}  // namespace deformd::service
