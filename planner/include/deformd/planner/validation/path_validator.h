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
  // m, the least distance to anything occupied the path must keep over its whole motion; < 0 =
  // the checker's clearance(). Measured with CollisionChecker::MeasureProximity; a checker that
  // cannot measure is asked InCollision (contact only) instead.
  double clearance = -1.0;
};

// Which check a path failed.
enum class ValidationCheck {
  kNone,          // the path passed.
  kMalformed,     // empty, or a segment with fewer than two states.
  kEquilibrium,   // a state is not an equilibrium at its m, or none converges there.
  kStability,     // an equilibrium along the path is unstable (Definition 3).
  kElasticLimit,  // an equilibrium is beyond the elastic limits (Definition 4).
  kBranch,        // the shape jumps to another equilibrium branch.
  kContinuity,    // a segment does not start where the previous one ended, or a rigid segment
                  // changes m, or a deformation segment moves the object.
  kWorkspace,     // a surface point leaves the workspace.
  kCollision,     // the object meets an occupied voxel or obstacle.
  kClearance,     // the object comes closer to an obstacle than the clearance.
  kUnknownSpace,  // the object comes within the clearance of space the map does not know.
};
const char* ToString(ValidationCheck check);

struct ValidationReport {
  bool valid = false;
  ValidationCheck failed = ValidationCheck::kNone;
  std::string reason;  // empty when valid; otherwise which segment failed and why.
  // Where it failed: the segment, how far along it (0 at its start, 1 at its end), the object's
  // placement there and, for collision, clearance and unknown space, the centre (W) of the voxel
  // or the point of the obstacle it comes nearest.
  std::size_t segment = 0;
  double segment_fraction = 0.0;
  Pose X_WO = Pose::Identity();
  Eigen::Vector3d p_W_obstacle = Eigen::Vector3d::Zero();
  // m: the least distance to the world's obstacles over the whole motion, a lower bound from the
  // checked states (between two of them, distance d_i and d_j and surface move s, no point comes
  // nearer than (d_i + d_j - s) / 2); at most the distance searched (clearance + max_move +
  // resolution / 2: a state with nothing within it counts as that far), 0 with a checker that
  // cannot measure.
  double min_clearance_m = 0.0;
  double clearance_m = 0.0;  // the bound checked.
  std::size_t equilibria_solved = 0;
  std::size_t collision_checks = 0;
  double largest_move = 0.0;         // m, largest surface move between two checked states.
  double largest_shape_error = 0.0;  // m, largest gap to the planner's states at segment ends.
};

// Validates `path` for `model` in the world of `checker`, every surface point inside `workspace`
// (W), every point of the object at least the clearance from every obstacle throughout the
// motion. The path's first state must be an equilibrium at its m (re-solved from its state).
// @throws std::invalid_argument when an option is out of range (a negative or non-finite max_move
//         or shape_tolerance, a negative max_halvings, a NaN clearance).
ValidationReport ValidatePath(const PlannedPath& path, const ElasticModel& model,
                              const CollisionChecker& checker, const Box3& workspace,
                              const ValidationOptions& options = {});

}  // namespace deformd::planner
