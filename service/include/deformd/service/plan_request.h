// Checking a plan request at the service boundary (DESIGN.md §2: code below the service receives
// values that are already valid). A request either becomes a ValidatedPlanRequest in planner terms
// or is refused with the status to answer, the field that is wrong and why, in words.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "deformd/planner/geometry.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/service/config.h"
#include "deformd/service/message_text.h"
#include "deformd/srv/Plan.h"

namespace deformd::service {

/// A plan request whose every field was checked against the configuration.
struct ValidatedPlanRequest {
  /// The configured object; points into the ServiceConfig, which outlives the request.
  const ObjectConfig* object = nullptr;
  /// When true, start_constraint and X_WO_start are unset: the caller supplies where the client's
  /// last trajectory ended.
  bool start_from_last_trajectory = false;
  /// Actuator constraints m (model units: m, rad), each inside the object's ranges.
  Eigen::VectorXd start_constraint;
  Eigen::VectorXd goal_constraint;
  /// Object placements X_WO inside the workspace, rotations normalised.
  planner::Pose X_WO_start = planner::Pose::Identity();
  planner::Pose X_WO_goal = planner::Pose::Identity();
  double deadline_s = 0.0;
  double stream_rate_hz = 0.0;
  double velocity_scaling = 1.0;
  double acceleration_scaling = 1.0;
  std::uint64_t seed = 0;
  /// The best (BEST) or the first valid path (FIRST).
  planner::PathQuality quality = planner::PathQuality::kBest;
};

/// Why a request is not planned: the status to answer with, the field at fault, and a message
/// that starts with the field's name ("goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m").
struct RequestRefusal {
  deformd::srv::PlanStatus status = deformd::srv::INVALID_REQUEST;
  std::string field;
  std::string message;
};

/// Checks every field of `request` against `config`: a known object (else UNKNOWN_OBJECT), finite
/// numbers, the object's number of constraint values and their ranges, poses inside the workspace
/// with unit quaternions (within 1e-3), a deadline in (0, limits.max_deadline_s], a stream rate in
/// [limits.min_stream_rate_hz, limits.max_stream_rate_hz], scalings in (0, 1] and a quality of
/// BEST or FIRST (BEST_BY_DEADLINE is a reply's; a value past the enum is no quality); anything
/// else is INVALID_REQUEST naming the field. Never throws for any request content.
std::variant<ValidatedPlanRequest, RequestRefusal> ValidatePlanRequest(
    const deformd::srv::Plan_Request& request, const ServiceConfig& config);

}  // namespace deformd::service
