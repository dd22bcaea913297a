// Rigid placements X_WO of the object frame as points of R^6 (translation, rotation vector), the
// paper's interpolation between two of them, and the bound on surface motion it implies (§4.3).
#pragma once

#include <Eigen/Core>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// (p_WO, ρ·log(R_WO)): the translation (m) and the rotation vector (rad) scaled by `radius` (m), so
// both halves are lengths. The KD tree indexes this embedding.
Vector6d PlacementCoordinates(const Pose& X_WO, double radius);

// The pose at fraction s ∈ [0, 1] of the §4.3 rigid motion from X_a to X_b: the translation moves
// linearly, the rotation turns about the relative rotation vector log(R_a^T R_b) linearly in s.
Pose InterpolatePlacement(const Pose& X_a, const Pose& X_b, double s);

// Upper bound (m) on how far any point within `radius` of O moves along the whole rigid motion
// X_a -> X_b of InterpolatePlacement: |Δp| + θ·radius, θ the relative rotation angle.
double RigidMotionBound(const Pose& X_a, const Pose& X_b, double radius);

// d_r of §4.3: Euclidean distance of the relative motion in R^6 with the rotation scaled by radius:
// sqrt(|Δp|² + (radius·θ)²) (m).
double PlacementDistance(const Pose& X_a, const Pose& X_b, double radius);

// Builds X_WO from a translation (m) and roll-pitch-yaw angles (rad, R =
// Rz(yaw)·Ry(pitch)·Rx(roll)).
Pose PoseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);

// The largest distance (m) of a sample or mesh vertex of `shape` from the origin of O.
double ShapeRadius(const Shape& shape);

}  // namespace deformd::planner
