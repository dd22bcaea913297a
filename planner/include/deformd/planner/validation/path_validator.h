// An independent check of a returned path (Definition 5), written apart from the planner's own
// checks: it re-solves the equilibria along the path's constraint lines at fine steps with a fresh
// solver and re-checks continuity, stability, elastic limits, workspace and collision.
#pragma once

#include <cstddef>
#include <string>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/world.h"

namespace deformd::planner {

struct ValidationOptions {
  double max_move = 0.0;  // m, largest surface move between two checked states; 0 = resolution / 2.
  // m, how far the re-solved shape may lie from the planner's state at a segment's end (a larger
  // gap means the planner's path is on another equilibrium branch); 0 = max_move.
  double shape_tolerance = 0.0;
  int max_halvings = 16;  // step halvings before a shape change is called a jump.
};

struct ValidationReport {
  bool valid = false;
  std::string reason;  // empty when valid; otherwise which segment failed and why.
  std::size_t equilibria_solved = 0;
  std::size_t collision_checks = 0;
  double largest_move = 0.0;         // m, largest surface move between two checked states.
  double largest_shape_error = 0.0;  // m, largest gap to the planner's states at segment ends.
};

// Validates `path` for `model` in the world of `checker`, every surface point inside `workspace`
// (W). The path's first state must be an equilibrium at its m (re-solved from its state).
ValidationReport ValidatePath(const PlannedPath& path, const ElasticModel& model,
                              const CollisionChecker& checker, const Box3& workspace,
                              const ValidationOptions& options = {});

}  // namespace deformd::planner
