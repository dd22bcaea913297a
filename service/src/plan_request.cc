#include "deformd/service/plan_request.h"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <vector>

namespace deformd::service {
namespace {

using deformd::srv::Plan_Request;

std::string Shown(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// A client's text as a reply may echo it: at most kEchoBytes, printable ASCII (others as '?'),
// with the length said when cut, so a 1 MB object_id costs a reply 100 bytes.
constexpr std::size_t kEchoBytes = 64;
std::string Echoed(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < kEchoBytes; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    out.push_back(c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?');
  }
  if (text.size() > kEchoBytes) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

RequestRefusal Invalid(const std::string& field, const std::string& what) {
  return {deformd::srv::INVALID_REQUEST, field, field + ": " + what};
}

std::optional<RequestRefusal> CheckConstraint(const std::vector<double>& values,
                                              const std::string& field,
                                              const planner::ObjectSpec& spec,
                                              Eigen::VectorXd* out) {
  const auto& params = spec.constraints;
  if (values.size() != params.size()) {
    std::string names;
    for (const auto& p : params) {
      names += (names.empty() ? "" : ", ") + p.name;
    }
    return Invalid(field, "expected " + std::to_string(params.size()) + " values (" + names +
                              "), got " + std::to_string(values.size()));
  }
  out->resize(static_cast<Eigen::Index>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    const double v = values[i];
    const auto& p = params[i];
    if (!std::isfinite(v)) {
      return Invalid(f, "must be a finite number, got " + Shown(v));
    }
    if (v < p.min || v > p.max) {
      return RequestRefusal{deformd::srv::INVALID_REQUEST, f,
                            f + " (" + p.name + "): " + Shown(v) + " " + p.unit + " is outside [" +
                                Shown(p.min) + ", " + Shown(p.max) + "] " + p.unit};
    }
    (*out)[static_cast<Eigen::Index>(i)] = v;
  }
  return std::nullopt;
}

std::optional<RequestRefusal> CheckPose(const geometry_msgs::msg::Pose& pose,
                                        const std::string& field, const WorkspaceBounds& ws,
                                        planner::Pose* out) {
  const auto& p = pose.position();
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
    return Invalid(field + ".position", "must be finite, got (" + Shown(p.x()) + ", " +
                                            Shown(p.y()) + ", " + Shown(p.z()) + ")");
  }
  if (!ws.Contains(p.x(), p.y(), p.z())) {
    return Invalid(field + ".position", "(" + Shown(p.x()) + ", " + Shown(p.y()) + ", " +
                                            Shown(p.z()) + ") m is outside the workspace [" +
                                            Shown(ws.min[0]) + ", " + Shown(ws.max[0]) + "] x [" +
                                            Shown(ws.min[1]) + ", " + Shown(ws.max[1]) + "] x [" +
                                            Shown(ws.min[2]) + ", " + Shown(ws.max[2]) + "] m");
  }
  const auto& q = pose.orientation();
  const Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());
  const double norm = quat.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-3) {
    return Invalid(field + ".orientation",
                   "must be a unit quaternion (x, y, z, w), its norm is " + Shown(norm));
  }
  *out = planner::Pose::Identity();
  out->linear() = quat.normalized().toRotationMatrix();
  out->translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
  return std::nullopt;
}

std::optional<RequestRefusal> CheckRange(double v, const std::string& field, double lo, double hi,
                                         bool lo_open, const std::string& unit) {
  const bool below = lo_open ? !(v > lo) : !(v >= lo);
  if (!std::isfinite(v) || below || v > hi) {
    return Invalid(field, std::string("must be ") + (lo_open ? "> " : ">= ") + Shown(lo) +
                              " and <= " + Shown(hi) + unit + ", got " + Shown(v));
  }
  return std::nullopt;
}

// The request's PathQuality, a uint32 on the wire that may hold any value.
std::optional<RequestRefusal> CheckQuality(deformd::srv::PathQuality quality,
                                           planner::PathQuality* out) {
  switch (static_cast<std::uint32_t>(quality)) {
    case deformd::srv::BEST:
      *out = planner::PathQuality::kBest;
      return std::nullopt;
    case deformd::srv::FIRST:
      *out = planner::PathQuality::kFirst;
      return std::nullopt;
    case deformd::srv::BEST_BY_DEADLINE:
      return Invalid("quality",
                     "BEST_BY_DEADLINE (2) is what a reply says of its path, not a request; ask "
                     "for BEST (0), which returns the best found by the deadline, or FIRST (1)");
    default:
      return Invalid("quality", std::to_string(static_cast<std::uint32_t>(quality)) +
                                    " is not a path quality: BEST (0) for the best path, FIRST "
                                    "(1) for the first valid one");
  }
}

}  // namespace

std::variant<ValidatedPlanRequest, RequestRefusal> ValidatePlanRequest(
    const Plan_Request& r, const ServiceConfig& config) {
  if (r.object_id().empty()) {
    return Invalid("object_id", "must name the object to plan for");
  }
  const ObjectConfig* object = config.FindObject(r.object_id());
  if (object == nullptr) {
    std::string served;
    for (const ObjectConfig& o : config.objects) {
      served += (served.empty() ? "" : ", ") + o.id;
    }
    return RequestRefusal{deformd::srv::UNKNOWN_OBJECT, "object_id",
                          "object_id: unknown object '" + Echoed(r.object_id()) +
                              "'; this deformd serves: " + served};
  }
  ValidatedPlanRequest v;
  v.object = object;
  v.start_from_last_trajectory = r.start_from_last_trajectory();
  if (!v.start_from_last_trajectory) {
    if (auto bad = CheckConstraint(r.start_constraint(), "start_constraint", object->spec,
                                   &v.start_constraint)) {
      return *bad;
    }
    if (auto bad = CheckPose(r.start_pose(), "start_pose", config.workspace, &v.X_WO_start)) {
      return *bad;
    }
  }
  if (auto bad = CheckConstraint(r.goal_constraint(), "goal_constraint", object->spec,
                                 &v.goal_constraint)) {
    return *bad;
  }
  if (auto bad = CheckPose(r.goal_pose(), "goal_pose", config.workspace, &v.X_WO_goal)) {
    return *bad;
  }
  if (auto bad = CheckRange(r.deadline_s(), "deadline_s", 0.0, config.max_deadline_s, true, " s")) {
    return *bad;
  }
  if (auto bad = CheckRange(r.stream_rate_hz(), "stream_rate_hz", config.min_stream_rate_hz,
                            config.max_stream_rate_hz, false, " Hz")) {
    return *bad;
  }
  if (auto bad = CheckRange(r.velocity_scaling(), "velocity_scaling", 0.0, 1.0, true, "")) {
    return *bad;
  }
  if (auto bad = CheckRange(r.acceleration_scaling(), "acceleration_scaling", 0.0, 1.0, true, "")) {
    return *bad;
  }
  if (auto bad = CheckQuality(r.quality(), &v.quality)) {
    return *bad;
  }
  v.deadline_s = r.deadline_s();
  v.stream_rate_hz = r.stream_rate_hz();
  v.velocity_scaling = r.velocity_scaling();
  v.acceleration_scaling = r.acceleration_scaling();
  v.seed = r.seed();
  return v;
}

}  // namespace deformd::service
