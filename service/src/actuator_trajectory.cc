#include "deformd/service/actuator_trajectory.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "deformd/service/trajectory_stream.h"
#include "ros_geometry.h"

namespace deformd::service {
namespace {

geometry_msgs::msg::Transform ToTransform(const planner::Pose& X) {
  geometry_msgs::msg::Transform t;
  SetXyz(t.translation(), X.translation());
  SetRotation(t.rotation(), X.rotation());
  return t;
}

geometry_msgs::msg::Vector3 ToVector3(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Vector3 out;
  SetXyz(out, v);
  return out;
}

// The twist in W that takes X_before to X_after in dt s.
geometry_msgs::msg::Twist Twist(const planner::Pose& X_before, const planner::Pose& X_after,
                                double dt) {
  geometry_msgs::msg::Twist twist;
  if (!(dt > 0.0)) {
    return twist;
  }
  twist.linear(ToVector3((X_after.translation() - X_before.translation()) / dt));
  const Eigen::AngleAxisd R(X_after.rotation() * X_before.rotation().transpose());
  twist.angular(ToVector3(R.axis() * (R.angle() / dt)));
  return twist;
}

builtin_interfaces::msg::Duration ToDuration(double seconds) {
  const auto ns = static_cast<std::int64_t>(std::llround(seconds * 1e9));
  builtin_interfaces::msg::Duration d;
  d.sec(static_cast<std::int32_t>(ns / 1000000000));
  d.nanosec(static_cast<std::uint32_t>(ns % 1000000000));
  return d;
}

}  // namespace

trajectory_msgs::msg::MultiDOFJointTrajectory ActuatorTrajectory(
    const std::vector<planner::TrajectorySample>& samples, const std::array<std::string, 2>& names,
    const builtin_interfaces::msg::Time& stamp) {
  trajectory_msgs::msg::MultiDOFJointTrajectory out;
  out.header().stamp(stamp);
  out.header().frame_id(kWorldFrame);
  out.joint_names({names[0], names[1]});
  out.points().reserve(samples.size());
  const std::size_t n = samples.size();
  for (std::size_t i = 0; i < n; ++i) {
    const planner::TrajectorySample& s = samples[i];
    trajectory_msgs::msg::MultiDOFJointTrajectoryPoint point;
    point.transforms({ToTransform(s.X_WA1), ToTransform(s.X_WA2)});
    if (i > 0 && i + 1 < n) {
      const double dt = samples[i + 1].t - samples[i - 1].t;
      point.velocities({Twist(samples[i - 1].X_WA1, samples[i + 1].X_WA1, dt),
                        Twist(samples[i - 1].X_WA2, samples[i + 1].X_WA2, dt)});
    } else {
      point.velocities({geometry_msgs::msg::Twist(), geometry_msgs::msg::Twist()});
    }
    point.time_from_start(ToDuration(s.t));
    out.points().push_back(std::move(point));
  }
  return out;
}

}  // namespace deformd::service
