// Deterministic map changes for the cost-of-change benchmark: a fraction of a map's occupied voxels
// flipped, half of them occupied -> free and half free -> occupied, all near a given path, so a
// re-plan has to repair what the change touched (DESIGN.md §5, the dynamic-roadmap idea).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/roadmap/planned_path.h"

namespace deformd::bench {

struct ChangedMap {
  perception::OccupancyMap map;
  std::size_t occupied_before = 0;  // leaf voxels at the finest depth.
  std::size_t freed = 0;            // occupied -> free.
  std::size_t filled = 0;           // free or unknown -> occupied.
};

// Flips round(fraction · occupied leaf voxels) voxels of `map` (at least 1): half of them
// occupied -> free, drawn by `seed` among the 3/2·n occupied voxels nearest `near`; the other half
// free or unknown -> occupied, drawn by `seed` among the voxels inside `limits` whose distance from
// the nearest point of `near` is in [inner, band] (m, in whole voxels): near the path, but leaving
// it `inner` of clearance, so the change re-opens the path's checks without walling it in.
// With `cluster`, both halves are instead the voxels nearest one point of `near` drawn by `seed`
// (still at least `inner` from the path): one local change, as when an object moves, rather than
// changes strewn along the whole path.
// @throws std::invalid_argument when fraction is not in (0, 1], `near` is empty, the distances are
// out of order or the workspace spans more than 5e7 voxels.
ChangedMap ChangeMapNear(const perception::OccupancyMap& map, double fraction,
                         const std::vector<Eigen::Vector3d>& near, double inner, double band,
                         const planner::Box3& limits, bool cluster, std::uint64_t seed);

// Points in W on the surface swept along `path`: samples, mesh vertices and triangle centroids of
// every state of a deformation segment, and of poses along each rigid segment at most `spacing`
// (m) of surface motion apart.
std::vector<Eigen::Vector3d> PathSurfacePoints(const planner::PlannedPath& path,
                                               const planner::ElasticModel& model, double spacing);

}  // namespace deformd::bench
