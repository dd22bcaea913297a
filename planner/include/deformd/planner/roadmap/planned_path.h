// A path the roadmap returns, as segments that are straight lines in the planner's parameters (a
// rigid motion at one deformation, or a deformation path at one placement), and its time
// parameterisation into actuator samples (DESIGN.md §5).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/roadmap/placement.h"

namespace deformd::planner {

// One configuration (m, x, X_WO) along a path.
struct PathState {
  Eigen::VectorXd m;  // constraint values.
  Eigen::VectorXd x;  // equilibrium state the planner found for m.
  Pose X_WO = Pose::Identity();
};

// A rigid segment holds its two ends (same m and x; X_WO moves by InterpolatePlacement). A
// deformation segment holds every state the planner checked along a straight line in m at one X_WO.
struct PathSegment {
  enum class Kind { kRigid, kDeformation };
  Kind kind = Kind::kRigid;
  std::vector<PathState> states;
};

struct PlannedPath {
  std::vector<PathSegment> segments;
  int distinct_deformations = 0;  // distinct deformations of the roadmap nodes on the path (§4.3).
  double length = 0.0;            // sum of d = d_d + d_r over its edges (m).
  bool empty() const { return segments.empty(); }
  const PathState& front() const { return segments.front().states.front(); }
  const PathState& back() const { return segments.back().states.back(); }
};

// Per-parameter limits of the actuators' motion. Placement parameters are the translation of O
// (x, y, z in m, m/s, m/s²) and the components of the rotation vector of each rigid motion (rad).
struct MotionLimits {
  Eigen::VectorXd m_velocity;      // per constraint parameter, unit/s, > 0.
  Eigen::VectorXd m_acceleration;  // per constraint parameter, unit/s², > 0.
  Vector6d placement_velocity = Vector6d::Constant(0.1);
  Vector6d placement_acceleration = Vector6d::Constant(0.2);
};

// One sample of the actuator trajectory.
struct TrajectorySample {
  double t = 0.0;  // s from the start.
  Eigen::VectorXd m;
  Pose X_WO = Pose::Identity();
  Pose X_WA1 = Pose::Identity();      // X_WO · X_OA1.
  Pose X_WA2 = Pose::Identity();      // X_WO · X_OA2(m).
  std::vector<Eigen::Vector3d> p_WS;  // the shape's samples in W, when asked for.
  // The equilibrium branch of the shape, numbered as Deformation::branch; -1 when not known
  // (TimeParameterize does not look states up in a library).
  int branch = -1;
};

// Times every segment with a trapezoidal velocity profile (rest to rest) under the limits and
// samples the whole path every 1/rate_hz s (and at its end). Shapes are blended linearly between
// the planner's states (they lie at most one check step apart). @throws std::invalid_argument when
// a limit is not positive, a limit vector has the wrong size, or rate_hz <= 0.
std::vector<TrajectorySample> TimeParameterize(const PlannedPath& path, const ElasticModel& model,
                                               const MotionLimits& limits, double rate_hz,
                                               bool with_shapes);

// Duration (s) of the trapezoidal parameterisation of `path`. Same preconditions.
double PathDuration(const PlannedPath& path, const MotionLimits& limits);

}  // namespace deformd::planner
