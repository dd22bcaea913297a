// Private to perception/: exact distances between a triangle and an axis-aligned box, for
// measuring clearance (the checker's InCollision answers overlap only).
#pragma once

#include <Eigen/Core>

namespace deformd::perception::internal {

// The least distance (m) between triangle (a, b, c) and the closed box [lo, hi], all in one
// frame; 0 when they meet. Two disjoint convex polytopes come nearest at a vertex of one and the
// other, or at an edge of each: the triangle's vertices against the box, the box's corners
// against the triangle, and the edges against each other.
double TriangleBoxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c, const Eigen::Vector3d& lo,
                           const Eigen::Vector3d& hi);

// Distance between the boxes [lo1, hi1] and [lo2, hi2]; 0 when they meet. Inline: the clearance
// search calls it for every triangle near every voxel.
inline double BoxBoxDistance(const Eigen::Vector3d& lo1, const Eigen::Vector3d& hi1,
                             const Eigen::Vector3d& lo2, const Eigen::Vector3d& hi2) {
  const Eigen::Vector3d gap = (lo2 - hi1).cwiseMax(lo1 - hi2).cwiseMax(Eigen::Vector3d::Zero());
  return gap.norm();
}

}  // namespace deformd::perception::internal
