#include "deformd/planner/roadmap/placement.h"

#include <algorithm>
#include <cmath>

namespace deformd::planner {

Vector6d PlacementCoordinates(const Pose& X_WO, double radius) {
  const Eigen::AngleAxisd aa(X_WO.rotation());
  Vector6d v;
  v.head<3>() = X_WO.translation();
  v.tail<3>() = radius * aa.angle() * aa.axis();
  return v;
}

Pose InterpolatePlacement(const Pose& X_a, const Pose& X_b, double s) {
  const Eigen::Matrix3d R_ab = X_a.rotation().transpose() * X_b.rotation();
  const Eigen::AngleAxisd aa(R_ab);
  Pose X = Pose::Identity();
  X.linear() = X_a.rotation() * Eigen::AngleAxisd(s * aa.angle(), aa.axis()).toRotationMatrix();
  X.translation() = (1.0 - s) * X_a.translation() + s * X_b.translation();
  return X;
}

double RigidMotionBound(const Pose& X_a, const Pose& X_b, double radius) {
  const Eigen::AngleAxisd aa(X_a.rotation().transpose() * X_b.rotation());
  return (X_b.translation() - X_a.translation()).norm() + std::abs(aa.angle()) * radius;
}

double PlacementDistance(const Pose& X_a, const Pose& X_b, double radius) {
  const Eigen::AngleAxisd aa(X_a.rotation().transpose() * X_b.rotation());
  const double turn = radius * std::abs(aa.angle());
  return std::sqrt((X_b.translation() - X_a.translation()).squaredNorm() + turn * turn);
}

Pose PoseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Pose X = Pose::Identity();
  X.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = xyz;
  return X;
}

double ShapeRadius(const Shape& shape) {
  double r2 = 0.0;
  for (const auto& p : shape.samples) r2 = std::max(r2, p.squaredNorm());
  for (const auto& p : shape.vertices) r2 = std::max(r2, p.squaredNorm());
  return std::sqrt(r2);
}

}  // namespace deformd::planner
