// Immutable world snapshots: the map and the static obstacles the planner checks against, with a
// version and the region whose occupancy changed since the previous snapshot (DESIGN.md §6).
// Planner threads read one snapshot while the next one is built.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/planner/geometry.h"
#include "deformd/planner/world.h"

namespace deformd::perception {

struct SnapshotOptions {
  double occupancy_threshold = 0.5;  // a voxel is occupied at this probability or above, (0, 1).
  // m, >= 0: occupied voxels are dilated by this distance (every voxel that comes within the
  // margin of an occupied voxel becomes occupied) and boxes grow by it on every side, so a check
  // against the snapshot is a check with clearance. Mesh obstacles are rasterised into the voxel
  // map before dilation when the margin is positive.
  double clearance_margin = 0.0;
  // m, in [0, clearance_margin]: the least distance to anything occupied that a motion keeps when
  // its checked configurations are free in this snapshot and its surface points move at most
  // 2 (clearance_margin - clearance) between two checks (a point on the way is within half a
  // step of a checked position). What the checker reports as its clearance().
  double clearance = 0.0;
  // Space the map does not know (no node in the OctoMap, or outside the bounds of its nodes) is an
  // obstacle, dilated as occupied voxels are. Needs the voxel grid: a map whose known bounds,
  // grown by the margin, span more than 2^27 voxels is refused.
  bool unknown_is_occupied = false;
  // Added to clearance_margin and clearance, in voxels of the map (so "one voxel" follows the
  // map in force), >= 0.
  double clearance_margin_voxels = 0.0;
  double clearance_voxels = 0.0;
  bool operator==(const SnapshotOptions& o) const {
    return occupancy_threshold == o.occupancy_threshold && clearance_margin == o.clearance_margin &&
           clearance == o.clearance && unknown_is_occupied == o.unknown_is_occupied &&
           clearance_margin_voxels == o.clearance_margin_voxels &&
           clearance_voxels == o.clearance_voxels;
  }
};

// Occupied leaf voxels as half-open intervals of Morton codes at leaf depth 16 (the order in which
// OctoMap numbers children), sorted and disjoint; a pruned leaf is one interval, so pruned and
// unpruned trees of the same occupancy have the same intervals.
using VoxelIntervals = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

class WorldSnapshot {
 public:
  struct Geometry;  // the FCL objects, in perception/src (kept out of this header).

  std::uint64_t version() const { return version_; }
  double resolution() const { return resolution_; }  // leaf size of the map, m (0 without map).
  double occupancy_threshold() const { return options_.occupancy_threshold; }
  // m, in force for this snapshot's map (the options' metres plus their voxels).
  double clearance_margin() const { return margin_; }
  double clearance() const { return clearance_; }
  bool unknown_is_occupied() const { return options_.unknown_is_occupied; }
  const SnapshotOptions& options() const { return options_; }
  // The map as decoded, before dilation; empty when the snapshot has no map.
  const std::optional<OccupancyMap>& map() const { return map_; }
  const Scene& obstacles() const { return obstacles_; }
  // The boxes (in W) whose occupancy differs from the previous snapshot's.
  const planner::ChangedRegion& changed_region() const { return changed_; }
  // Bounds in W of everything that can collide (dilated voxels and obstacles); empty if none.
  const planner::Box3& occupied_bounds() const { return occupied_bounds_; }
  const planner::Box3& map_occupied_bounds() const { return map_bounds_; }
  // Occupied leaf voxels of the map the checker uses (after threshold and dilation); with
  // unknown_is_occupied, the obstacle voxels within the grid's key box (everything beyond it is
  // an obstacle too).
  const VoxelIntervals& occupied_voxels() const { return voxels_; }
  std::uint64_t num_occupied_voxels() const;
  const Geometry& geometry() const { return *geometry_; }

  // Builds a snapshot of `map` (may be empty) and `obstacles`; its version is previous's + 1 (1
  // without previous) and its changed region is the difference to `previous` (everything occupied
  // when there is none). O(map nodes); the map is shared, not copied, when the margin is 0.
  // @throws std::invalid_argument when the options or an obstacle are out of range;
  // std::runtime_error when, under a margin, a mesh leaves the voxel key range or the dilation
  // would visit more than 2e8 voxels.
  static std::shared_ptr<const WorldSnapshot> Build(std::optional<OccupancyMap> map,
                                                    Scene obstacles, const SnapshotOptions& options,
                                                    const WorldSnapshot* previous);

  // The empty world, version 0: what WorldState holds before its first update.
  // @throws std::invalid_argument when the options are out of range.
  static std::shared_ptr<const WorldSnapshot> Empty(const SnapshotOptions& options);

  WorldSnapshot(const WorldSnapshot&) = delete;
  WorldSnapshot& operator=(const WorldSnapshot&) = delete;
  ~WorldSnapshot();

 private:
  WorldSnapshot() = default;
  // The parts of Build, in its order; each fills the members named (margin_ and options_ set).
  // Voxels, resolution_ and map_bounds_ with unknown space as obstacle:
  void BuildUnknownAsObstacleVoxels(const std::optional<OccupancyMap>& map, const Scene& obstacles,
                                    bool meshes_as_voxels, Geometry& geometry);
  // The same without: the map's voxels, dilated by the margin when there is one.
  void BuildKnownVoxels(const std::optional<OccupancyMap>& map, const Scene& obstacles,
                        bool meshes_as_voxels, Geometry& geometry);
  // changed_: what differs from `previous` (everything, without one).
  void FindChanges(const WorldSnapshot* previous, const Scene& obstacles, const Geometry& geometry);

  std::uint64_t version_ = 0;
  double resolution_ = 0.0;
  double margin_ = 0.0, clearance_ = 0.0;
  SnapshotOptions options_;
  std::optional<OccupancyMap> map_;
  Scene obstacles_;
  planner::ChangedRegion changed_;
  planner::Box3 occupied_bounds_;
  planner::Box3 map_bounds_;
  VoxelIntervals voxels_;
  VoxelIntervals raw_voxels_;  // before dilation, when the checker tests them at the margin.
  std::unique_ptr<const Geometry> geometry_;
};

// The occupied voxel intervals of `map` at `occupancy_threshold`. O(nodes).
VoxelIntervals OccupiedVoxelIntervals(const OccupancyMap& map, double occupancy_threshold);

// The leaf voxels occupied in exactly one of `a` and `b`, as intervals. O(|a| + |b|).
VoxelIntervals SymmetricDifference(const VoxelIntervals& a, const VoxelIntervals& b);

// The leaf voxels occupied in `a` and not in `b`, as intervals. O(|a| + |b|).
VoxelIntervals Difference(const VoxelIntervals& a, const VoxelIntervals& b);

// Converts voxel intervals to the fewest aligned cubes that cover exactly them, in W.
// @pre resolution > 0.
std::vector<planner::Box3> IntervalsToBoxes(const VoxelIntervals& intervals, double resolution);

// Holds the snapshot in force and builds the next one; the previous snapshot stays in force when a
// decode fails. Safe to call from several threads: readers take `current()` while an update runs.
class WorldState {
 public:
  // @throws std::invalid_argument when the options are out of range.
  explicit WorldState(SnapshotOptions options = {}, DecodeLimits limits = {});
  // One snapshot per entry of `variants` (e.g. one per distinct clearance in use) from each map,
  // decoded once; an update is accepted only when every variant builds.
  // @throws std::invalid_argument when `variants` is empty or an entry is out of range.
  WorldState(std::vector<SnapshotOptions> variants, DecodeLimits limits);

  // The snapshot in force of variant `variant` (0 for the single-options constructor): version
  // 0, empty, until the first map or obstacle set is accepted. @pre variant < num_variants().
  std::shared_ptr<const WorldSnapshot> current(std::size_t variant = 0) const;
  std::size_t num_variants() const { return options_.size(); }

  // Outcome of an update: the version in force afterwards, and why an update was refused.
  struct UpdateResult {
    bool accepted = false;
    std::string error;
    std::uint64_t version = 0;
    double decode_seconds = 0.0;
    double build_seconds = 0.0;
  };

  // Decodes an octomap_msgs/Octomap payload (see DecodeOctomapMessage) and publishes it.
  UpdateResult UpdateFromMessage(std::string_view id, double resolution, bool binary,
                                 std::string_view data);
  // Decodes a `.bt` / `.ot` file and publishes it.
  UpdateResult UpdateFromFile(const std::string& path);
  // Publishes an already decoded map.
  UpdateResult UpdateMap(OccupancyMap map);
  // Replaces the static obstacles (the map stays) and publishes the result.
  UpdateResult SetObstacles(Scene obstacles);

 private:
  // Publishes a decoded map, or reports why the decode failed and keeps the snapshot.
  UpdateResult PublishDecoded(DecodeResult decoded);
  // Builds from the new map and/or obstacles (the current ones where not given) and swaps.
  UpdateResult Publish(std::optional<OccupancyMap> map, std::optional<Scene> obstacles,
                       double decode_seconds);

  const std::vector<SnapshotOptions> options_;
  const DecodeLimits limits_;
  std::mutex update_mutex_;           // one build at a time
  mutable std::mutex current_mutex_;  // guards current_ only for the pointer swap
  std::vector<std::shared_ptr<const WorldSnapshot>> current_;
};

}  // namespace deformd::perception
