// The two actuators' trajectories as ROS 2 types: what a cell's arms follow (DESIGN.md §5, §7).
// One trajectory_msgs/MultiDOFJointTrajectory per plan, one "joint" per actuator: point i holds
// the grip frames of sample i in the world frame W, X_WA1 = X_WO·X_OA1 and X_WA2 = X_WO·X_OA2(m),
// as geometry_msgs/Transform, with their twists in W.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "builtin_interfaces/msg/Time.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "trajectory_msgs/msg/MultiDOFJointTrajectory.h"

namespace deformd::service {

/// The actuator trajectory of `samples`, stamped `stamp`, in frame kWorldFrame. joint_names are
/// `names` (actuator 1, then 2); velocities are central differences (linear in m/s, angular as
/// the rotation vector rate in rad/s, both in W), zero at the first and last point (the path
/// starts and ends at rest); no accelerations. @pre samples is not empty and times increase.
trajectory_msgs::msg::MultiDOFJointTrajectory ActuatorTrajectory(
    const std::vector<planner::TrajectorySample>& samples, const std::array<std::string, 2>& names,
    const builtin_interfaces::msg::Time& stamp);

}  // namespace deformd::service
