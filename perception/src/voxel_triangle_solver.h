// Private to perception/: FCL's GJK solver with an exact, allocation-free box-triangle test.
// FCL's own test runs EPA, which allocates, whenever GJK finds a box and a triangle overlapping,
// even when no contact point is asked for; voxels and boxes against triangles are all we check.
#pragma once

#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/detail/gjk_solver_indep.h>

#include "deformd/planner/geometry.h"

namespace deformd::perception::internal {

// The separating-axis test, shared with the planner.
using planner::TriangleMeetsCentredBox;

class VoxelTriangleSolver : public fcl::detail::GJKSolver_indep<double> {
 public:
  using Base = fcl::detail::GJKSolver_indep<double>;
  using Base::shapeTriangleIntersect;

  // FCL's signature: box `s` at tf1, triangle (P1, P2, P3) at tf2.
  bool shapeTriangleIntersect(const fcl::Boxd& s, const fcl::Transform3d& tf1,
                              const Eigen::Vector3d& P1, const Eigen::Vector3d& P2,
                              const Eigen::Vector3d& P3, const fcl::Transform3d& tf2,
                              Eigen::Vector3d* contact_points, double* penetration_depth,
                              Eigen::Vector3d* normal) const {
    if (contact_points || penetration_depth || normal) {
      return Base::shapeTriangleIntersect(s, tf1, P1, P2, P3, tf2, contact_points,
                                          penetration_depth, normal);
    }
    const fcl::Transform3d X_BT = tf1.inverse(Eigen::Isometry) * tf2;
    return TriangleMeetsCentredBox(X_BT * P1, X_BT * P2, X_BT * P3, s.side / 2);
  }
};

}  // namespace deformd::perception::internal
