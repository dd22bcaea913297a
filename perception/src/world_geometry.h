// Private to perception/: the FCL objects of one world snapshot, built once and only read after.
#pragma once

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>

#include <memory>
#include <vector>

#include "deformd/perception/world_snapshot.h"

namespace deformd::perception {

struct WorldSnapshot::Geometry {
  // The occupancy the checker uses: the decoded map, or its dilation by the clearance margin.
  std::shared_ptr<const octomap::OcTree> octree;
  std::shared_ptr<const fcl::OcTreed> fcl_octree;  // null when nothing is occupied.

  struct Obstacle {
    std::shared_ptr<const fcl::CollisionGeometryd> geometry;
    fcl::Transform3d X_WG;
    planner::Box3 bounds_W;
  };
  std::vector<Obstacle> obstacles;  // boxes (grown by the margin) and meshes checked exactly.
};

}  // namespace deformd::perception
