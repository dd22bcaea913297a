// Eigen values into the fields of the ROS 2 geometry messages (Point, Vector3, Quaternion, and
// the parts of Pose and Transform), which fastddsgen gives setters of the same names.
#pragma once

#include <Eigen/Geometry>

namespace deformd::service {

/// Sets a message's x, y, z from `v` (geometry_msgs Point or Vector3).
template <class Xyz>
void SetXyz(Xyz& msg, const Eigen::Vector3d& v) {
  msg.x(v.x());
  msg.y(v.y());
  msg.z(v.z());
}

/// Sets a geometry_msgs Quaternion from the rotation matrix `R`.
template <class Quaternion>
void SetRotation(Quaternion& msg, const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  msg.x(q.x());
  msg.y(q.y());
  msg.z(q.z());
  msg.w(q.w());
}

}  // namespace deformd::service
