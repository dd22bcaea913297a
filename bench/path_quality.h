// Path quality for the benchmark, measured the same way for deformd's paths and OMPL's: the path
// walked again with a fresh solver at the planners' check step, its equilibria, workspace and
// collisions re-checked, and its distinct deformations, length, largest strain against the
// elastic limits and least clearance reported.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/world.h"

namespace deformd::bench {

// One straight motion: m moves linearly from m_a to m_b while the placement moves from X_a to X_b,
// either along the §4.3 rigid motion (InterpolatePlacement) or with translation and roll, pitch,
// yaw linear (OMPL's interpolation in its real-vector space).
struct PathMotion {
  Eigen::VectorXd m_a, m_b;
  planner::Pose X_a = planner::Pose::Identity(), X_b = planner::Pose::Identity();
  bool rpy_linear = false;
  Eigen::Vector3d xyz_a = Eigen::Vector3d::Zero(), xyz_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_a = Eigen::Vector3d::Zero(), rpy_b = Eigen::Vector3d::Zero();
  // The planner's state at the motion's end, when it gives one: the walk's shape must end there
  // (within the check step). With `guided`, each step may also be solved from it, and the walk
  // takes whichever stable, admissible equilibrium lies nearest the previous step's (continuity
  // is still checked step by step): from a flat plate both buckling branches are continuations,
  // and the planner's state says which one it took.
  Eigen::VectorXd x_b;
  bool guided = false;
  // The motion goes on with the previous one's straight line (one planner segment in steps):
  // length and distinct deformations count the segment's ends only.
  bool continues = false;
};

struct PathQuality {
  bool checked = false;  // a path was walked.
  // Every checked state an equilibrium (converged, stable, admissible), the shape continuous (no
  // jump to another branch), every surface point in the workspace, at least the checker's
  // clearance() from every obstacle (MeasureProximity; InCollision where it cannot measure).
  bool passed = false;
  std::string reason;             // empty when passed.
  int distinct_deformations = 0;  // distinct constraint values among the segments' ends.
  double length = 0.0;            // m, Σ d_d + d_r (§4.3) over the segments, from their ends.
  double max_strain_ratio = 0.0;  // largest max(stretch / limit, curvature / limit) checked.
  double min_clearance = std::numeric_limits<double>::infinity();  // m, least MeasureProximity.
  double clearance_searched = 0.0;  // m, how far it was measured (min_clearance is capped there).
  std::size_t states = 0;           // states checked.
  std::size_t motions = 0;
};

struct PathQualityOptions {
  double check_step = 0.005;  // m, largest surface-sample move between two checked states.
  double radius = 0.0;        // m, scales rotations in d_r (the library's largest shape radius).
  double clearance_search = 0.0;  // m, how far proximity is measured.
};

// Walks `motions` in order, each step solved from the previous state (and the motion's guide),
// the first from `x_start` when it has the model's size, else cold. @pre motions are consecutive
// (each starts where the previous ended), sizes match the model.
PathQuality MeasurePath(const std::vector<PathMotion>& motions, const Eigen::VectorXd& x_start,
                        const planner::ElasticModel& model, const planner::SolverOptions& solver,
                        const planner::CollisionChecker& checker, const planner::Box3& workspace,
                        const PathQualityOptions& options);

// deformd's path as motions, guided by its states: a rigid segment from its first to its last
// placement, a deformation segment from each of its states to the next.
std::vector<PathMotion> MotionsOf(const planner::PlannedPath& path);

}  // namespace deformd::bench
