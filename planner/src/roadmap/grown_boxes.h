// The boxes a configuration's workspace cells are made of, shared by the cell records
// (RoadmapPlanner::AppendCells) and the map-change test against filled voxels
// (RoadmapPlanner::ConfigurationMeets), which must see exactly the same boxes for repair to be
// exact.
#pragma once

#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner::internal {

// Calls visit(box) for each triangle's bounds and each sample's that is not a mesh vertex, of
// `shape` at X_WO (world frame), grown by `margin` (m) on every side; stops at the first visit that
// returns true and returns true then.
template <typename Visit>
bool VisitGrownBoxes(const Shape& shape, const Pose& X_WO, double margin, Visit&& visit) {
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(margin);
  thread_local std::vector<Eigen::Vector3d> p;
  if (!shape.triangles.empty()) {
    p.resize(shape.vertices.size());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = X_WO * shape.vertices[i];
    for (const auto& t : shape.triangles) {
      Box3 box(p[t[0]]);
      box.extend(p[t[1]]);
      box.extend(p[t[2]]);
      if (visit(Box3(box.min() - grow, box.max() + grow))) return true;
    }
    // Samples that are the mesh's vertices (plates) lie in the triangles' boxes already.
    if (SamplesAreVertices(shape)) return false;
  }
  for (const auto& s : shape.samples) {
    const Eigen::Vector3d w = X_WO * s;
    if (visit(Box3(w - grow, w + grow))) return true;
  }
  return false;
}

}  // namespace deformd::planner::internal
