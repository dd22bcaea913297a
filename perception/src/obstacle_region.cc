#include "deformd/perception/obstacle_region.h"

#include <vector>

#include "world_geometry.h"

namespace deformd::perception {
namespace {

// `outer` less `inner`, as at most six boxes.
std::vector<planner::Box3> BoxMinus(const planner::Box3& outer, const planner::Box3& inner) {
  if (outer.isEmpty()) return {};
  if (!outer.intersects(inner)) return {outer};
  std::vector<planner::Box3> out;
  Eigen::Vector3d lo = outer.min(), hi = outer.max();
  for (int axis = 0; axis < 3; ++axis) {
    if (inner.min()[axis] > lo[axis]) {
      Eigen::Vector3d top = hi;
      top[axis] = inner.min()[axis];
      out.emplace_back(lo, top);
      lo[axis] = inner.min()[axis];
    }
    if (inner.max()[axis] < hi[axis]) {
      Eigen::Vector3d bottom = lo;
      bottom[axis] = inner.max()[axis];
      out.emplace_back(bottom, hi);
      hi[axis] = inner.max()[axis];
    }
  }
  return out;
}

}  // namespace

planner::ChangedRegion ChangeFromEmptyWorld(const WorldSnapshot& world, const planner::Box3& within,
                                            std::uint64_t from_version) {
  planner::ChangedRegion change;
  change.from_version = from_version;
  change.to_version = world.version();
  change.sided = true;
  auto add = [&](const planner::Box3& box) {
    const planner::Box3 clipped = box.intersection(within);
    if (!clipped.isEmpty()) change.filled.push_back(clipped);
  };
  const WorldSnapshot::Geometry& geometry = world.geometry();
  if (world.resolution() > 0) {
    for (const planner::Box3& b : IntervalsToBoxes(world.occupied_voxels(), world.resolution())) {
      add(b);
    }
  }
  if (geometry.outside_is_obstacle) {
    const auto& grid = geometry.grid;
    if (grid.empty() || world.resolution() <= 0) {
      add(within);  // the world knows nothing: all of it is an obstacle.
    } else {
      for (const planner::Box3& b : BoxMinus(within, grid.BoundsW(world.resolution()))) add(b);
    }
  }
  for (const WorldSnapshot::Geometry::Obstacle& o : geometry.obstacles) add(o.bounds_W);
  change.boxes = change.filled;
  return change;
}

}  // namespace deformd::perception
