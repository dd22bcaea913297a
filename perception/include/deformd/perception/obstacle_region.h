// What a world snapshot's checker may count as an obstacle, as boxes: the change that leads from
// the empty world (nothing occupied) to the snapshot, which a workspace roadmap grown with no map
// is repaired by (DESIGN.md §5, §8: unknown space is never free).
#pragma once

#include <cstdint>

#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/geometry.h"
#include "deformd/planner/world.h"

namespace deformd::perception {

// The sided change from the empty world (version `from_version`) to `world`, within `within` (W):
// filled holds, clipped to `within`, every voxel the checker counts occupied (dilated by the
// clearance margin as it tests them), the unknown space when the world counts it as an obstacle
// (its grid's unknown voxels and everything beyond the grid), and the static obstacles' bounds;
// freed is empty. A shape inside `within` that meets none of the filled boxes is free in `world`.
planner::ChangedRegion ChangeFromEmptyWorld(const WorldSnapshot& world, const planner::Box3& within,
                                            std::uint64_t from_version);

}  // namespace deformd::perception
