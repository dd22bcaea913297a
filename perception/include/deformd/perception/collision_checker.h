// The planner's collision checker over one world snapshot: a shape of a deformation, placed at
// X_WO, against the snapshot's voxels and static obstacles, through FCL. Shape BVHs are built on
// first use and shared by every checker through a cache bounded in bytes.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/world.h"

namespace deformd::perception {

// BVHs (OBBRSS trees over the shape's triangles) keyed by shape_key, least recently used evicted
// first once their bytes exceed `max_bytes`. Lookups take a shared lock on one of several shards,
// so planner threads do not serialise on hits. Thread-safe.
class ShapeBvhCache {
 public:
  struct Entry;  // defined in perception/src

  // @throws std::invalid_argument when max_bytes is 0.
  explicit ShapeBvhCache(std::size_t max_bytes = std::size_t{256} << 20);
  ~ShapeBvhCache();
  ShapeBvhCache(const ShapeBvhCache&) = delete;
  ShapeBvhCache& operator=(const ShapeBvhCache&) = delete;

  // The BVH of `shape`, built now if `shape_key` is not cached. Never null.
  // @throws std::invalid_argument when the shape has no triangles or a triangle index is out of
  // range.
  std::shared_ptr<const Entry> Get(std::uint64_t shape_key, const planner::Shape& shape);

  std::size_t bytes() const;  // memory held by cached BVHs, as FCL counts it plus our records.
  std::size_t size() const;   // cached shapes.
  std::size_t max_bytes() const { return max_bytes_; }
  std::uint64_t hits() const { return hits_.load(std::memory_order_relaxed); }
  std::uint64_t misses() const { return misses_.load(std::memory_order_relaxed); }

 private:
  struct Shard;
  void EvictIfOver();

  const std::size_t max_bytes_;
  std::unique_ptr<Shard[]> shards_;
  std::atomic<std::size_t> bytes_{0};
  std::atomic<std::uint64_t> clock_{0};
  std::atomic<std::uint64_t> hits_{0};
  std::atomic<std::uint64_t> misses_{0};
};

// Answers CollisionChecker queries for one snapshot. The checker is immutable; InCollision is safe
// from several threads and allocates nothing once a thread's buffers have grown (each thread
// reuses one vertex buffer and one FCL result object).
class WorldCollisionChecker final : public planner::CollisionChecker {
 public:
  // How the map's voxels are searched; both give the same answers (tests compare them).
  enum class Method {
    // The snapshot's voxel bit grid: each triangle, placed in W, against the occupied voxels its
    // bounds cover, by the separating-axis test. No BVH (one is built only for static obstacles).
    // Falls back to kFclOctree for a map whose bounds the grid does not cover.
    kVoxelGrid,
    kFclOctree,  // FCL's octree traversal against the shape's cached BVH.
  };

  // @pre world != nullptr, cache != nullptr.
  WorldCollisionChecker(std::shared_ptr<const WorldSnapshot> world,
                        std::shared_ptr<ShapeBvhCache> cache, Method method = Method::kVoxelGrid);

  // True when a triangle of `shape` (frame O) at X_WO touches an occupied voxel (after dilation)
  // or a static obstacle, in W. Voxels and boxes are solid, so a shape inside one is found; mesh
  // obstacles are surfaces, so a shape wholly inside a closed mesh without meeting a face is not.
  // A shape whose bounding box misses everything returns at once.
  // @throws std::invalid_argument for a shape without triangles, with a triangle index out of
  // range or a non-finite vertex (as ShapeBvhCache::Get).
  bool InCollision(std::uint64_t shape_key, const planner::Shape& shape,
                   const planner::Pose& X_WO) const override;

  // InCollision with a witness: the occupied voxel a triangle meets (kVoxelGrid), or the bounds
  // of the static obstacle it meets; empty when FCL's octree traversal found the voxel. Under
  // unknown_is_occupied the voxel grid answers whatever the method (a voxel beyond the grid's box
  // is an obstacle: the witness is the one holding a vertex there).
  bool FindCollision(std::uint64_t shape_key, const planner::Shape& shape,
                     const planner::Pose& X_WO, planner::Box3* witness) const override;

  // For a sided region into this snapshot's version, with the voxel grid (or no voxels at all;
  // under an exact margin, its undilated voxels tested at the margin):
  // a checker of the grid's voxels whose interior a filled box's interior meets and of the static
  // obstacles whose bounds meet a filled box, by the same tests. nullptr otherwise, or when the
  // filled boxes span more than 2^24 voxels.
  std::unique_ptr<planner::CollisionChecker> FilledPart(
      const planner::ChangedRegion& region) const override;

  // The least distance between the shape's triangles and the snapshot's obstacles before
  // dilation: occupied voxels, unknown ones (unknown_is_occupied: inside the grid's box the
  // voxels the map does not know free, beyond it everything), boxes and meshes (through FCL).
  // Exact for voxels and boxes. false (nothing measured) for a map the voxel grid does not cover.
  // @throws std::invalid_argument for a shape FindCollision refuses.
  bool MeasureProximity(std::uint64_t shape_key, const planner::Shape& shape,
                        const planner::Pose& X_WO, double max_distance,
                        planner::ObstacleProximity* out) const override;

  double clearance() const override { return world_->clearance(); }
  double motion_step() const override {
    return 2.0 * (world_->clearance_margin() - world_->clearance());
  }
  double resolution() const override { return world_->resolution(); }
  std::uint64_t version() const override { return world_->version(); }
  const WorldSnapshot& world() const { return *world_; }

 private:
  std::shared_ptr<const WorldSnapshot> world_;
  std::shared_ptr<ShapeBvhCache> cache_;
  Method method_;
};

}  // namespace deformd::perception
