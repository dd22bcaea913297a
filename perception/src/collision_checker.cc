#include "deformd/perception/collision_checker.h"

#include <fcl/narrowphase/collision.h>

#include <limits>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "raster.h"
#include "voxel_triangle_solver.h"
#include "world_geometry.h"

namespace deformd::perception {
namespace {

constexpr std::size_t kShards = 16;

std::size_t ShardOf(std::uint64_t key) {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 60) % kShards;
}

// One contact is enough to answer. The solver is ours (GJKSolver_indep with an allocation-free
// box-triangle test; libccd's solver allocates its support objects per test).
const fcl::CollisionRequestd& Request() {
  static const fcl::CollisionRequestd request = [] {
    fcl::CollisionRequestd r(/*num_max_contacts=*/1, /*enable_contact=*/false);
    r.gjk_solver_type = fcl::GST_INDEP;
    return r;
  }();
  return request;
}

const internal::VoxelTriangleSolver& Solver() {
  static const internal::VoxelTriangleSolver solver;
  return solver;
}

}  // namespace

struct ShapeBvhCache::Entry {
  fcl::BVHModel<fcl::OBBRSSd> bvh;
  planner::Box3 bounds_O;  // of the triangles' vertices
  std::size_t bytes = 0;
  mutable std::atomic<std::uint64_t> last_used{0};
};

struct ShapeBvhCache::Shard {
  mutable std::shared_mutex mutex;
  std::unordered_map<std::uint64_t, std::shared_ptr<const Entry>> entries;
};

ShapeBvhCache::ShapeBvhCache(std::size_t max_bytes)
    : max_bytes_(max_bytes), shards_(new Shard[kShards]) {
  if (max_bytes == 0) throw std::invalid_argument("shape BVH cache needs a byte budget above 0");
}

ShapeBvhCache::~ShapeBvhCache() = default;

std::shared_ptr<const ShapeBvhCache::Entry> ShapeBvhCache::Get(std::uint64_t shape_key,
                                                             const planner::Shape& shape) {
  Shard& shard = shards_[ShardOf(shape_key)];
  {
    std::shared_lock<std::shared_mutex> lock(shard.mutex);
    const auto it = shard.entries.find(shape_key);
    if (it != shard.entries.end()) {
      it->second->last_used.store(clock_.fetch_add(1, std::memory_order_relaxed),
                                  std::memory_order_relaxed);
      hits_.fetch_add(1, std::memory_order_relaxed);
      return it->second;
    }
  }
  misses_.fetch_add(1, std::memory_order_relaxed);
  internal::CheckTriangles(shape, "shape " + std::to_string(shape_key));
  auto entry = std::make_shared<Entry>();
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(shape.triangles.size());
  for (const Eigen::Vector3i& t : shape.triangles) {
    triangles.emplace_back(t[0], t[1], t[2]);
    for (int i = 0; i < 3; ++i) entry->bounds_O.extend(shape.vertices[t[i]]);
  }
  entry->bvh.beginModel(static_cast<int>(triangles.size()), static_cast<int>(shape.vertices.size()));
  entry->bvh.addSubModel(shape.vertices, triangles);
  entry->bvh.endModel();
  // BVHModel::memUsage returns a status in FCL 0.7, not bytes: count what the model holds.
  entry->bytes = sizeof(Entry) +
                 static_cast<std::size_t>(entry->bvh.getNumBVs()) * sizeof(fcl::BVNode<fcl::OBBRSSd>) +
                 triangles.size() * (sizeof(fcl::Triangle) + sizeof(unsigned int)) +
                 shape.vertices.size() * sizeof(Eigen::Vector3d);
  entry->last_used.store(clock_.fetch_add(1, std::memory_order_relaxed));
  {
    std::unique_lock<std::shared_mutex> lock(shard.mutex);
    const auto [it, inserted] = shard.entries.emplace(shape_key, entry);
    if (!inserted) return it->second;  // another thread built it first
  }
  bytes_.fetch_add(entry->bytes);
  EvictIfOver();
  return entry;
}

void ShapeBvhCache::EvictIfOver() {
  static std::mutex evict_mutex;  // one evictor at a time; lookups go on meanwhile
  std::lock_guard<std::mutex> guard(evict_mutex);
  while (bytes_.load() > max_bytes_ && size() > 1) {
    std::size_t victim_shard = kShards;
    std::uint64_t victim_key = 0;
    std::uint64_t oldest = std::numeric_limits<std::uint64_t>::max();
    for (std::size_t s = 0; s < kShards; ++s) {
      std::shared_lock<std::shared_mutex> lock(shards_[s].mutex);
      for (const auto& [key, entry] : shards_[s].entries) {
        const std::uint64_t t = entry->last_used.load(std::memory_order_relaxed);
        if (t < oldest) oldest = t, victim_shard = s, victim_key = key;
      }
    }
    if (victim_shard == kShards) return;
    std::unique_lock<std::shared_mutex> lock(shards_[victim_shard].mutex);
    const auto it = shards_[victim_shard].entries.find(victim_key);
    if (it == shards_[victim_shard].entries.end()) continue;
    bytes_.fetch_sub(it->second->bytes);
    shards_[victim_shard].entries.erase(it);  // checkers still holding it keep it alive
  }
}

std::size_t ShapeBvhCache::bytes() const { return bytes_.load(); }

std::size_t ShapeBvhCache::size() const {
  std::size_t n = 0;
  for (std::size_t s = 0; s < kShards; ++s) {
    std::shared_lock<std::shared_mutex> lock(shards_[s].mutex);
    n += shards_[s].entries.size();
  }
  return n;
}

WorldCollisionChecker::WorldCollisionChecker(std::shared_ptr<const WorldSnapshot> world,
                                             std::shared_ptr<ShapeBvhCache> cache)
    : world_(std::move(world)), cache_(std::move(cache)) {
  if (!world_ || !cache_) {
    throw std::invalid_argument("WorldCollisionChecker needs a world snapshot and a BVH cache");
  }
}

bool WorldCollisionChecker::InCollision(std::uint64_t shape_key, const planner::Shape& shape,
                                        const planner::Pose& X_WO) const {
  const std::shared_ptr<const ShapeBvhCache::Entry> entry = cache_->Get(shape_key, shape);
  const planner::Box3 bounds_W = internal::TransformedBounds(entry->bounds_O, X_WO);
  if (!bounds_W.intersects(world_->occupied_bounds())) return false;  // quick reject

  // One result per thread, cleared per call: its contact vector keeps its capacity.
  thread_local fcl::CollisionResultd result;
  const WorldSnapshot::Geometry& geometry = world_->geometry();
  if (geometry.fcl_octree && bounds_W.intersects(world_->map_occupied_bounds())) {
    static const fcl::Transform3d kIdentity = fcl::Transform3d::Identity();
    result.clear();
    fcl::collide(geometry.fcl_octree.get(), kIdentity, &entry->bvh, X_WO, &Solver(), Request(),
                 result);
    if (result.isCollision()) return true;
  }
  for (const WorldSnapshot::Geometry::Obstacle& o : geometry.obstacles) {
    if (!bounds_W.intersects(o.bounds_W)) continue;
    result.clear();
    fcl::collide(o.geometry.get(), o.X_WG, &entry->bvh, X_WO, &Solver(), Request(), result);
    if (result.isCollision()) return true;
  }
  return false;
}

}  // namespace deformd::perception
