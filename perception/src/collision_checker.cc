#include "deformd/perception/collision_checker.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "deformd/planner/check.h"
#include "raster.h"
#include "triangle_distance.h"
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

// floor(x) as an int, held within ±2^30 (a NaN gives 0): keys of coordinates far beyond
// OctoMap's 16-bit keys, as a shape placed anywhere may have, without overflowing int.
int FloorToInt(double x) {
  constexpr double kFar = double{1 << 30};
  const double f = std::floor(x);
  return static_cast<int>(f > kFar ? kFar : f < -kFar ? -kFar : f == f ? f : 0.0);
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
  DEFORMD_REQUIRE(max_bytes > 0, "shape BVH cache needs a byte budget above 0");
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
  entry->bvh.beginModel(static_cast<int>(triangles.size()),
                        static_cast<int>(shape.vertices.size()));
  entry->bvh.addSubModel(shape.vertices, triangles);
  entry->bvh.endModel();
  // BVHModel::memUsage returns a status in FCL 0.7, not bytes: count what the model holds.
  entry->bytes =
      sizeof(Entry) +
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
                                             std::shared_ptr<ShapeBvhCache> cache, Method method)
    : world_(std::move(world)), cache_(std::move(cache)), method_(method) {
  DEFORMD_REQUIRE(world_ && cache_, "WorldCollisionChecker needs a world snapshot and a BVH cache");
}

bool WorldCollisionChecker::InCollision(std::uint64_t shape_key, const planner::Shape& shape,
                                        const planner::Pose& X_WO) const {
  planner::Box3 witness;
  return FindCollision(shape_key, shape, X_WO, &witness);
}

namespace {

// The first voxel of `grid` (in leaf keys) that the triangle (a, b, c) in W meets, in *key; false
// when it meets none. Visits the voxels of the triangle's bounds (grown by a hair, so a triangle on
// a voxel face visits both sides) and tests each occupied one exactly.
// With `outside_is_obstacle`, a triangle reaching beyond the grid's box on an axis has a vertex
// there, in a voxel that is an obstacle: *key is that voxel.
bool TriangleMeetsGrid(const WorldSnapshot::Geometry::VoxelGrid& grid, double resolution,
                       bool outside_is_obstacle, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c, Eigen::Array3i* key) {
  const double inv = 1.0 / resolution;
  const double hair = 1e-9 * resolution;
  const Eigen::Array3d lo_W = a.array().min(b.array()).min(c.array()) - hair;
  const Eigen::Array3d hi_W = a.array().max(b.array()).max(c.array()) + hair;
  Eigen::Array3i lo, hi;
  for (int i = 0; i < 3; ++i) {
    const double l = std::floor(lo_W[i] * inv) + kKeyOrigin;
    const double h = std::floor(hi_W[i] * inv) + kKeyOrigin;
    const double g0 = grid.key_lo[i], g1 = grid.key_lo[i] + grid.dims[i] - 1;
    if (outside_is_obstacle && (l < g0 || h > g1)) {
      const Eigen::Vector3d* vertex = &a;
      for (const Eigen::Vector3d* v : {&a, &b, &c}) {
        if ((l < g0 && (*v)[i] < (*vertex)[i]) || (l >= g0 && (*v)[i] > (*vertex)[i])) vertex = v;
      }
      for (int j = 0; j < 3; ++j) {
        (*key)[j] = FloorToInt((*vertex)[j] * inv) + kKeyOrigin;
      }
      return true;
    }
    if (h < g0 || l > g1) return false;
    lo[i] = static_cast<int>(std::max(l, g0));
    hi[i] = static_cast<int>(std::min(h, g1));
  }
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(resolution / 2);
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      for (int x = lo[0]; x <= hi[0]; ++x) {
        if (!grid.Occupied(x, y, z)) continue;
        // OctoMap's keyToCoord: the voxel's centre.
        const Eigen::Vector3d centre((x - kKeyOrigin + 0.5) * resolution,
                                     (y - kKeyOrigin + 0.5) * resolution,
                                     (z - kKeyOrigin + 0.5) * resolution);
        if (internal::TriangleMeetsCentredBox(a - centre, b - centre, c - centre, half)) {
          *key = Eigen::Array3i(x, y, z);
          return true;
        }
      }
    }
  }
  return false;
}

// Whether triangle (a, b, c) in W comes within `margin` (m, > 0) of a set voxel of `grid` (or,
// with `outside_is_obstacle`, of the space beyond its box): exactly, by the triangle-cube
// distance. *key is that voxel.
bool TriangleNearGrid(const WorldSnapshot::Geometry::VoxelGrid& grid, double resolution,
                      bool outside_is_obstacle, double margin, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b, const Eigen::Vector3d& c, Eigen::Array3i* key) {
  const double inv = 1.0 / resolution;
  const Eigen::Vector3d tri_lo = a.cwiseMin(b).cwiseMin(c), tri_hi = a.cwiseMax(b).cwiseMax(c);
  if (outside_is_obstacle) {
    // Beyond the box on an axis: the vertex nearest that face decides.
    const planner::Box3 box = grid.BoundsW(resolution);
    const Eigen::Vector3d &box_lo = box.min(), &box_hi = box.max();
    for (int i = 0; i < 3; ++i) {
      const bool below = tri_lo[i] - box_lo[i] <= margin, above = box_hi[i] - tri_hi[i] <= margin;
      if (!below && !above) continue;
      const Eigen::Vector3d& v = below ? (a[i] == tri_lo[i]   ? a
                                          : b[i] == tri_lo[i] ? b
                                                              : c)
                                       : (a[i] == tri_hi[i]   ? a
                                          : b[i] == tri_hi[i] ? b
                                                              : c);
      for (int j = 0; j < 3; ++j) (*key)[j] = FloorToInt(v[j] * inv) + kKeyOrigin;
      (*key)[i] = below ? std::min((*key)[i], grid.key_lo[i] - 1)
                        : std::max((*key)[i], grid.key_lo[i] + grid.dims[i]);
      return true;
    }
  }
  if (grid.empty()) return false;
  Eigen::Array3i lo, hi;
  for (int i = 0; i < 3; ++i) {
    const double l = std::floor((tri_lo[i] - margin) * inv) + kKeyOrigin;
    const double h = std::floor((tri_hi[i] + margin) * inv) + kKeyOrigin;
    const double g0 = grid.key_lo[i], g1 = grid.key_lo[i] + grid.dims[i] - 1;
    if (h < g0 || l > g1) return false;
    lo[i] = static_cast<int>(std::max(l, g0));
    hi[i] = static_cast<int>(std::min(h, g1));
  }
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      for (int x = lo[0]; x <= hi[0]; ++x) {
        if (!grid.Occupied(x, y, z)) continue;
        const Eigen::Vector3d v_lo =
            (Eigen::Array3i(x, y, z) - kKeyOrigin).cast<double>().matrix() * resolution;
        const Eigen::Vector3d v_hi = v_lo + Eigen::Vector3d::Constant(resolution);
        if (internal::BoxBoxDistance(tri_lo, tri_hi, v_lo, v_hi) > margin) continue;
        if (internal::TriangleBoxDistance(a, b, c, v_lo, v_hi) <= margin) {
          *key = Eigen::Array3i(x, y, z);
          return true;
        }
      }
    }
  }
  return false;
}

// Whether a triangle within `box_W` (in W) may come within `margin` (m, >= 0) of a set voxel of
// `grid`, or of the space beyond its box when that is an obstacle: false only when no brick the
// box, grown by the margin and a hair, meets holds a set voxel (so a run of triangles whose bounds
// it holds is skipped whole, by the tests the triangles would get).
bool BlockMayMeetGrid(const WorldSnapshot::Geometry::VoxelGrid& grid, double resolution,
                      bool outside_is_obstacle, double margin, const planner::Box3& box_W) {
  const double inv = 1.0 / resolution;
  const double grow = margin + 1e-6 * resolution;
  Eigen::Array3i lo, hi;
  for (int i = 0; i < 3; ++i) {
    const double l = std::floor((box_W.min()[i] - grow) * inv) + kKeyOrigin;
    const double h = std::floor((box_W.max()[i] + grow) * inv) + kKeyOrigin;
    if (!std::isfinite(l) || !std::isfinite(h)) return true;
    const double g0 = grid.key_lo[i], g1 = grid.key_lo[i] + grid.dims[i] - 1;
    if (outside_is_obstacle && (l < g0 || h > g1)) return true;
    if (h < g0 || l > g1) return false;
    lo[i] = static_cast<int>(std::max(l, g0));
    hi[i] = static_cast<int>(std::min(h, g1));
  }
  return grid.MayHoldSet(lo, hi);
}

// Calls visit(t) for the triangles of `shape`, in order, but those of a block (the shape's runs of
// Shape::kBlockTriangles) whose bounds in W (`blocks_W`, one per block; empty: no blocks, every
// triangle is visited) `may_meet` rules out; stops at the first visit that returns true and
// returns true then.
template <typename MayMeet, typename Visit>
bool VisitTriangles(const planner::Shape& shape, const std::vector<planner::Box3>& blocks_W,
                    MayMeet&& may_meet, Visit&& visit) {
  if (blocks_W.empty()) {
    for (const Eigen::Vector3i& t : shape.triangles) {
      if (visit(t)) return true;
    }
    return false;
  }
  const std::size_t n = shape.triangles.size();
  for (std::size_t b = 0; b < blocks_W.size(); ++b) {
    if (!may_meet(blocks_W[b])) continue;
    const std::size_t end = std::min(n, (b + 1) * planner::Shape::kBlockTriangles);
    for (std::size_t k = b * planner::Shape::kBlockTriangles; k < end; ++k) {
      if (visit(shape.triangles[k])) return true;
    }
  }
  return false;
}

}  // namespace

namespace {

// The parts of a world one check runs against: a voxel grid (or, without one, the octree through
// FCL) and static obstacles.
struct CheckedParts {
  const WorldSnapshot::Geometry::VoxelGrid* grid = nullptr;  // null: the octree, if any.
  const fcl::OcTreed* octree = nullptr;
  planner::Box3 voxel_bounds;  // in W, of the occupied voxels checked.
  planner::Box3 bounds;        // in W, of everything checked.
  const std::vector<WorldSnapshot::Geometry::Obstacle>* obstacles = nullptr;
  bool outside_is_obstacle = false;  // beyond the grid's box (an empty grid: everywhere).
  // When set, voxels are tested exactly at `exact_margin` against this undilated grid.
  const WorldSnapshot::Geometry::VoxelGrid* raw = nullptr;
  double exact_margin = 0.0;
};

// FindCollision against `parts` (see WorldCollisionChecker::FindCollision).
bool Collide(const CheckedParts& parts, double resolution, ShapeBvhCache& cache,
             std::uint64_t shape_key, const planner::Shape& shape, const planner::Pose& X_WO,
             planner::Box3* witness) {
  witness->setEmpty();
  const bool by_grid = parts.grid != nullptr;
  std::shared_ptr<const ShapeBvhCache::Entry> entry;
  // The shape in W: its vertices (checked here, as ShapeBvhCache::Get would) and their bounds.
  // A shape with block bounds has indices in range and finite vertices (Shape::UpdateBlocks):
  // its bounds in W are its blocks', and a vertex is placed when a triangle first asks for it.
  thread_local std::vector<Eigen::Vector3d> p_W;
  thread_local std::vector<std::uint32_t> placed;  // == epoch: p_W holds the vertex in W.
  thread_local std::uint32_t epoch = 0;
  thread_local std::vector<planner::Box3> blocks_W;  // each block's bounds in W, when lazy.
  const bool lazy = by_grid && !shape.triangles.empty() && shape.HasBlocks();
  blocks_W.clear();
  planner::Box3 bounds_W;
  if (lazy) {
    if (!X_WO.matrix().allFinite()) return false;
    p_W.resize(shape.vertices.size());
    placed.resize(shape.vertices.size(), 0u);
    if (++epoch == 0) {
      std::fill(placed.begin(), placed.end(), 0u);
      epoch = 1;
    }
    for (const planner::Box3& block_O : shape.block_bounds) {
      blocks_W.push_back(internal::TransformedBounds(block_O, X_WO));
      bounds_W.extend(blocks_W.back());
    }
  } else if (by_grid) {
    if (shape.triangles.empty()) {
      internal::CheckTriangles(shape, "shape " + std::to_string(shape_key));  // throws
    }
    p_W.resize(shape.vertices.size());
    for (std::size_t i = 0; i < p_W.size(); ++i) {
      if (!shape.vertices[i].allFinite()) {
        internal::CheckTriangles(shape, "shape " + std::to_string(shape_key));  // throws
      }
      p_W[i] = X_WO * shape.vertices[i];
    }
    // A pose that is not finite places the shape nowhere (the octree path's bounds meet nothing).
    if (!X_WO.matrix().allFinite()) return false;
    const int n = static_cast<int>(p_W.size());
    for (const Eigen::Vector3i& t : shape.triangles) {
      if ((t.array() < 0).any() || (t.array() >= n).any()) {
        internal::CheckTriangles(shape, "shape " + std::to_string(shape_key));  // throws
      }
      for (int i = 0; i < 3; ++i) bounds_W.extend(p_W[t[i]]);
    }
  } else {
    entry = cache.Get(shape_key, shape);
    bounds_W = internal::TransformedBounds(entry->bounds_O, X_WO);
  }
  if (by_grid && parts.outside_is_obstacle && parts.grid->empty()) return true;  // nothing known
  if (!bounds_W.intersects(parts.bounds)) return false;                          // quick reject
  const auto vertex = [&](int i) -> const Eigen::Vector3d& {
    if (lazy && placed[i] != epoch) {
      p_W[i] = X_WO * shape.vertices[i];
      placed[i] = epoch;
    }
    return p_W[i];
  };

  // One result per thread, cleared per call: its contact vector keeps its capacity.
  thread_local fcl::CollisionResultd result;
  if (by_grid && parts.raw) {
    // A triangle within the margin of a voxel meets a voxel of the dilated grid (the one holding
    // its nearest point lies within the margin of that voxel): the grid's cheap test first, the
    // exact distance only for the triangles it cannot clear.
    Eigen::Array3i key;
    const bool dilated =
        parts.grid != parts.raw && (!parts.grid->empty() || parts.outside_is_obstacle);
    // A block is ruled out by the grid its triangles meet first: the dilated one, else the raw
    // one at the margin.
    const auto& coarse = dilated ? *parts.grid : *parts.raw;
    const double coarse_margin = dilated ? 0.0 : parts.exact_margin;
    const auto may_meet = [&](const planner::Box3& box) {
      return BlockMayMeetGrid(coarse, resolution, parts.outside_is_obstacle, coarse_margin, box);
    };
    const bool hit = VisitTriangles(shape, blocks_W, may_meet, [&](const Eigen::Vector3i& t) {
      if (dilated && !TriangleMeetsGrid(*parts.grid, resolution, parts.outside_is_obstacle,
                                        vertex(t[0]), vertex(t[1]), vertex(t[2]), &key)) {
        return false;
      }
      return TriangleNearGrid(*parts.raw, resolution, parts.outside_is_obstacle, parts.exact_margin,
                              vertex(t[0]), vertex(t[1]), vertex(t[2]), &key);
    });
    if (hit) {
      const Eigen::Vector3d min = (key - kKeyOrigin).cast<double>().matrix() * resolution;
      *witness = planner::Box3(min, min + Eigen::Vector3d::Constant(resolution));
      return true;
    }
  } else if (by_grid) {
    if (!parts.grid->empty() && bounds_W.intersects(parts.voxel_bounds)) {
      Eigen::Array3i key;
      const auto may_meet = [&](const planner::Box3& box) {
        return BlockMayMeetGrid(*parts.grid, resolution, parts.outside_is_obstacle, 0.0, box);
      };
      const bool hit = VisitTriangles(shape, blocks_W, may_meet, [&](const Eigen::Vector3i& t) {
        return TriangleMeetsGrid(*parts.grid, resolution, parts.outside_is_obstacle, vertex(t[0]),
                                 vertex(t[1]), vertex(t[2]), &key);
      });
      if (hit) {
        const Eigen::Vector3d min = (key - kKeyOrigin).cast<double>().matrix() * resolution;
        *witness = planner::Box3(min, min + Eigen::Vector3d::Constant(resolution));
        return true;
      }
    }
  } else if (parts.octree && bounds_W.intersects(parts.voxel_bounds)) {
    static const fcl::Transform3d kIdentity = fcl::Transform3d::Identity();
    result.clear();
    fcl::collide(parts.octree, kIdentity, &entry->bvh, X_WO, &Solver(), Request(), result);
    if (result.isCollision()) return true;  // the octree node is not named: no witness.
  }
  for (const WorldSnapshot::Geometry::Obstacle& o : *parts.obstacles) {
    if (!bounds_W.intersects(o.bounds_W)) continue;
    if (!entry) entry = cache.Get(shape_key, shape);
    result.clear();
    fcl::collide(o.geometry.get(), o.X_WG, &entry->bvh, X_WO, &Solver(), Request(), result);
    if (result.isCollision()) {
      *witness = o.bounds_W;  // the obstacle's box: it goes only when the obstacle goes.
      return true;
    }
  }
  return false;
}

// The voxels of `world`'s grid whose interior a filled box's interior meets, and its obstacles
// whose bounds meet a filled box: a superset, within the world, of what the change filled (its
// voxels are voxel-aligned blocks of the new grid; a new obstacle's filled box is its bounds).
class FilledPartChecker final : public planner::CollisionChecker {
 public:
  static constexpr double kMaxVoxels = double{1 << 24};  // 2 MB of bits.

  // nullptr when the filled voxels span more than kMaxVoxels.
  static std::unique_ptr<FilledPartChecker> Make(std::shared_ptr<const WorldSnapshot> world,
                                                 std::shared_ptr<ShapeBvhCache> cache,
                                                 const std::vector<planner::Box3>& filled) {
    std::unique_ptr<FilledPartChecker> part(
        new FilledPartChecker(std::move(world), std::move(cache)));
    const WorldSnapshot::Geometry& geometry = part->world_->geometry();
    const double res = part->world_->resolution();
    // Under an exact margin the part holds undilated voxels, tested at the margin as the world's.
    const bool exact = geometry.exact_margin > 0;
    const auto& all = exact ? geometry.undilated() : geometry.grid;
    // Keys of the voxels a box's interior meets, clipped to the world's grid.
    auto keys = [&](const planner::Box3& b, Eigen::Array3i* lo, Eigen::Array3i* hi) {
      const double hair = 1e-6;
      for (int i = 0; i < 3; ++i) {
        const double l = std::floor(b.min()[i] / res + hair) + kKeyOrigin;
        const double h = std::ceil(b.max()[i] / res - hair) - 1 + kKeyOrigin;
        (*lo)[i] = static_cast<int>(std::max(l, static_cast<double>(all.key_lo[i])));
        (*hi)[i] =
            static_cast<int>(std::min(h, static_cast<double>(all.key_lo[i] + all.dims[i] - 1)));
      }
      return ((*lo) <= (*hi)).all();
    };
    Eigen::Array3i lo_all = Eigen::Array3i::Constant(std::numeric_limits<int>::max());
    Eigen::Array3i hi_all = Eigen::Array3i::Constant(std::numeric_limits<int>::min());
    Eigen::Array3i lo, hi;
    if (!all.empty()) {
      for (const planner::Box3& b : filled) {
        if (b.isEmpty() || !b.sizes().allFinite() || !keys(b, &lo, &hi)) continue;
        lo_all = lo_all.min(lo);
        hi_all = hi_all.max(hi);
      }
    }
    auto& grid = part->grid_;
    if ((lo_all <= hi_all).all()) {
      const Eigen::Array3i dims = hi_all - lo_all + 1;
      if (dims.cast<double>().prod() > kMaxVoxels) return nullptr;
      grid.key_lo = lo_all;
      grid.dims = dims;
      grid.bits.assign((static_cast<std::size_t>(dims.cast<double>().prod()) + 63) / 64, 0u);
      for (const planner::Box3& b : filled) {
        if (b.isEmpty() || !b.sizes().allFinite() || !keys(b, &lo, &hi)) continue;
        for (int z = lo[2]; z <= hi[2]; ++z) {
          for (int y = lo[1]; y <= hi[1]; ++y) {
            for (int x = lo[0]; x <= hi[0]; ++x) {
              if (!all.Occupied(x, y, z) || grid.Occupied(x, y, z)) continue;
              grid.Set(x, y, z);
              const Eigen::Vector3d min =
                  (Eigen::Array3i(x, y, z) - kKeyOrigin).cast<double>().matrix() * res;
              part->parts_.voxel_bounds.extend(
                  planner::Box3(min, min + Eigen::Vector3d::Constant(res)));
            }
          }
        }
      }
    }
    grid.BuildBricks();
    for (const WorldSnapshot::Geometry::Obstacle& o : geometry.obstacles) {
      for (const planner::Box3& b : filled) {
        if (!b.intersects(o.bounds_W)) continue;
        part->obstacles_.push_back(o);
        break;
      }
    }
    part->parts_.grid = &grid;
    part->parts_.obstacles = &part->obstacles_;
    if (exact) {
      part->parts_.raw = &grid;  // the same grid: no dilated test before the exact one.
      part->parts_.exact_margin = geometry.exact_margin;
      if (!part->parts_.voxel_bounds.isEmpty()) {
        part->parts_.voxel_bounds.min().array() -= geometry.exact_margin;
        part->parts_.voxel_bounds.max().array() += geometry.exact_margin;
      }
    }
    part->parts_.bounds = part->parts_.voxel_bounds;
    for (const auto& o : part->obstacles_) part->parts_.bounds.extend(o.bounds_W);
    return part;
  }

  bool InCollision(std::uint64_t shape_key, const planner::Shape& shape,
                   const planner::Pose& X_WO) const override {
    planner::Box3 witness;
    return FindCollision(shape_key, shape, X_WO, &witness);
  }
  bool FindCollision(std::uint64_t shape_key, const planner::Shape& shape,
                     const planner::Pose& X_WO, planner::Box3* witness) const override {
    return Collide(parts_, world_->resolution(), *cache_, shape_key, shape, X_WO, witness);
  }
  double resolution() const override { return world_->resolution(); }
  std::uint64_t version() const override { return world_->version(); }

 private:
  FilledPartChecker(std::shared_ptr<const WorldSnapshot> world,
                    std::shared_ptr<ShapeBvhCache> cache)
      : world_(std::move(world)), cache_(std::move(cache)) {}

  std::shared_ptr<const WorldSnapshot> world_;
  std::shared_ptr<ShapeBvhCache> cache_;
  WorldSnapshot::Geometry::VoxelGrid grid_;
  std::vector<WorldSnapshot::Geometry::Obstacle> obstacles_;
  CheckedParts parts_;
};

}  // namespace

bool WorldCollisionChecker::FindCollision(std::uint64_t shape_key, const planner::Shape& shape,
                                          const planner::Pose& X_WO, planner::Box3* witness) const {
  const WorldSnapshot::Geometry& geometry = world_->geometry();
  CheckedParts parts;
  // Unknown space and an exact margin are the grid's alone: it answers them whatever the method.
  if ((method_ == Method::kVoxelGrid && !geometry.grid.empty()) || geometry.outside_is_obstacle ||
      geometry.exact_margin > 0) {
    parts.grid = &geometry.grid;
  }
  parts.outside_is_obstacle = geometry.outside_is_obstacle;
  if (parts.grid && geometry.exact_margin > 0) {
    parts.raw = &geometry.undilated();
    parts.exact_margin = geometry.exact_margin;
  }
  parts.octree = geometry.fcl_octree.get();
  parts.voxel_bounds = world_->map_occupied_bounds();
  parts.bounds = world_->occupied_bounds();
  parts.obstacles = &geometry.obstacles;
  return Collide(parts, world_->resolution(), *cache_, shape_key, shape, X_WO, witness);
}

std::unique_ptr<planner::CollisionChecker> WorldCollisionChecker::FilledPart(
    const planner::ChangedRegion& region) const {
  const WorldSnapshot::Geometry& geometry = world_->geometry();
  // Without the grid, the octree's own traversal decides: no part of it is named here.
  if (region.to_version != world_->version() || !region.sided ||
      (geometry.fcl_octree && (method_ != Method::kVoxelGrid || geometry.grid.empty()))) {
    return nullptr;
  }
  if (geometry.outside_is_obstacle) {
    // The part holds grid voxels only: a filled box beyond the grid's box is not in it.
    if (geometry.grid.empty()) return nullptr;
    const double res = world_->resolution();
    const planner::Box3 grid_W = geometry.grid.BoundsW(res);
    // Filled boxes are grown by an exact margin: so is the box they are held to.
    const double grow = geometry.exact_margin + 1e-9 * res;
    const planner::Box3 box(grid_W.min() - Eigen::Vector3d::Constant(grow),
                            grid_W.max() + Eigen::Vector3d::Constant(grow));
    for (const planner::Box3& b : region.filled) {
      if (!b.isEmpty() && !box.contains(b)) return nullptr;
    }
  }
  return FilledPartChecker::Make(world_, cache_, region.filled);
}

bool WorldCollisionChecker::MeasureProximity(std::uint64_t shape_key, const planner::Shape& shape,
                                             const planner::Pose& X_WO, double max_distance,
                                             planner::ObstacleProximity* out) const {
  using Kind = planner::ObstacleProximity::Kind;
  *out = planner::ObstacleProximity();
  const WorldSnapshot::Geometry& geometry = world_->geometry();
  const auto& grid = geometry.undilated();
  // A map the grid does not cover is not measured (FCL's octree traversal answers it).
  if (!geometry.outside_is_obstacle && grid.empty() && world_->num_occupied_voxels() > 0) {
    return false;
  }
  internal::CheckTriangles(shape, "shape " + std::to_string(shape_key));
  if (!X_WO.matrix().allFinite() || !(max_distance >= 0.0)) return false;
  thread_local std::vector<Eigen::Vector3d> p_W;
  thread_local std::vector<planner::Box3> tri_bounds;
  p_W.resize(shape.vertices.size());
  // The vertices' bounds hold every triangle's (CheckTriangles: a shape has triangles).
  planner::Box3 bounds_W;
  for (std::size_t i = 0; i < p_W.size(); ++i) {
    p_W[i] = X_WO * shape.vertices[i];
    bounds_W.extend(p_W[i]);
  }
  // Each triangle's bounds in W, once a voxel near the shape needs them.
  bool triangles_bounded = false;
  auto bound_triangles = [&] {
    triangles_bounded = true;
    tri_bounds.resize(shape.triangles.size());
    for (std::size_t k = 0; k < shape.triangles.size(); ++k) {
      const Eigen::Vector3i& t = shape.triangles[k];
      tri_bounds[k].setEmpty();
      for (int i = 0; i < 3; ++i) tri_bounds[k].extend(p_W[t[i]]);
    }
  };
  double best = max_distance;
  auto consider = [&](double d, Kind kind, const Eigen::Vector3d& p) {
    if (d < best || (d == 0.0 && out->kind == Kind::kNone)) {
      best = d;
      out->kind = kind;
      out->distance = d;
      out->p_W = p;
    }
  };
  const double res = world_->resolution();
  if (res > 0 && (!grid.empty() || geometry.outside_is_obstacle)) {
    const double inv = 1.0 / res;
    Eigen::Array3i lo, hi;
    for (int i = 0; i < 3; ++i) {
      lo[i] = FloorToInt((bounds_W.min()[i] - max_distance) * inv) + kKeyOrigin;
      hi[i] = FloorToInt((bounds_W.max()[i] + max_distance) * inv) + kKeyOrigin;
    }
    const bool inside =
        !grid.empty() && grid.Contains(lo[0], lo[1], lo[2]) && grid.Contains(hi[0], hi[1], hi[2]);
    if (geometry.outside_is_obstacle && grid.empty()) {
      consider(0.0, Kind::kUnknown, X_WO.translation());  // the map knows nothing.
    } else {
      // Beyond the grid's box: obstacles when unknown is, else nothing. The grid's own border
      // voxels are then obstacles too (the box is grown past the known leaves), so the search
      // stays within the box and one voxel beyond it.
      if (!inside && geometry.outside_is_obstacle) {
        lo = lo.max(grid.key_lo - 1);
        hi = hi.min(grid.key_lo + grid.dims);
      } else {
        lo = lo.max(grid.key_lo);
        hi = hi.min(grid.key_lo + grid.dims - 1);
      }
      const Eigen::Vector3d shape_lo = bounds_W.min(), shape_hi = bounds_W.max();
      Eigen::Array3i nearest_key = Eigen::Array3i::Constant(-1);
      bool nearest_set = false;
      // The triangles that may come within max_distance of a voxel, bucketed by cells of
      // kCell^3 voxels over the searched keys: a triangle is listed in every cell that its
      // bounds, grown by max_distance and a voxel either side, meet, so a voxel's cell lists
      // every triangle whose bounds come within max_distance of it (the others are skipped
      // unread, as the bounds test below would skip them).
      constexpr int kCell = 4;
      const Eigen::Array3i cells = ((hi - lo).max(-1) + kCell) / kCell;
      thread_local std::vector<std::uint32_t> cell_start, cell_fill, cell_triangles;
      auto cell_range = [&](std::size_t k, Eigen::Array3i* c_lo, Eigen::Array3i* c_hi) {
        for (int i = 0; i < 3; ++i) {
          const int k_lo = FloorToInt((tri_bounds[k].min()[i] - max_distance) * inv) - 1;
          const int k_hi = FloorToInt((tri_bounds[k].max()[i] + max_distance) * inv) + 1;
          (*c_lo)[i] = (std::max(k_lo + kKeyOrigin, lo[i]) - lo[i]) / kCell;
          (*c_hi)[i] = (std::min(k_hi + kKeyOrigin, hi[i]) - lo[i]);
          if ((*c_hi)[i] < 0) return false;
          (*c_hi)[i] /= kCell;
          if ((*c_lo)[i] > (*c_hi)[i]) return false;
        }
        return true;
      };
      const std::size_t num_cells =
          (cells > 0).all() ? static_cast<std::size_t>(cells.cast<std::size_t>().prod()) : 0;
      auto cell_index = [&](int cx, int cy, int cz) {
        return (static_cast<std::size_t>(cz) * cells[1] + cy) * cells[0] + cx;
      };
      // Built at the first occupied voxel near the shape: most states have none.
      bool bucketed = false;
      auto bucket = [&] {
        bucketed = true;
        if (!triangles_bounded) bound_triangles();
        cell_start.assign(num_cells + 1, 0);
        Eigen::Array3i c_lo, c_hi;
        for (int pass = 0; pass < 2; ++pass) {
          if (pass == 1) {
            for (std::size_t c = 0; c < num_cells; ++c) cell_start[c + 1] += cell_start[c];
            cell_triangles.resize(cell_start[num_cells]);
            cell_fill.assign(cell_start.begin(), cell_start.end() - 1);
          }
          for (std::size_t k = 0; k < shape.triangles.size(); ++k) {
            if (!cell_range(k, &c_lo, &c_hi)) continue;
            for (int cz = c_lo[2]; cz <= c_hi[2]; ++cz) {
              for (int cy = c_lo[1]; cy <= c_hi[1]; ++cy) {
                for (int cx = c_lo[0]; cx <= c_hi[0]; ++cx) {
                  const std::size_t c = cell_index(cx, cy, cz);
                  if (pass == 0) {
                    ++cell_start[c + 1];
                  } else {
                    cell_triangles[cell_fill[c]++] = static_cast<std::uint32_t>(k);
                  }
                }
              }
            }
          }
        }
      };
      // The voxels of the box in key order (x fastest) that are occupied, or beyond the grid
      // when that is an obstacle: a row's stretch inside the grid is read a word of bits at a
      // time, so the scan costs about the occupied voxels and not the box's volume.
      const int grid_x_lo = grid.key_lo[0], grid_x_hi = grid.key_lo[0] + grid.dims[0] - 1;
      for (int z = lo[2]; z <= hi[2] && num_cells > 0; ++z) {
        for (int y = lo[1]; y <= hi[1]; ++y) {
          const bool row_in = !grid.empty() && grid.Contains(grid_x_lo, y, z);
          for (int x = lo[0]; x <= hi[0]; ++x) {
            if (row_in && x >= grid_x_lo && x <= grid_x_hi) {
              const int last = std::min(hi[0], grid_x_hi);
              x = grid.NextOccupied(x, y, z, last);
              if (x > last) {
                x = last;  // the loop's ++x leaves the grid's stretch of the row.
                continue;
              }
            } else if (!geometry.outside_is_obstacle) {
              continue;
            }
            const Eigen::Vector3d v_lo =
                (Eigen::Array3i(x, y, z) - kKeyOrigin).cast<double>().matrix() * res;
            const Eigen::Vector3d v_hi = v_lo + Eigen::Vector3d::Constant(res);
            if (internal::BoxBoxDistance(shape_lo, shape_hi, v_lo, v_hi) >= best) continue;
            if (!bucketed) bucket();
            const std::size_t c =
                cell_index((x - lo[0]) / kCell, (y - lo[1]) / kCell, (z - lo[2]) / kCell);
            for (std::uint32_t i = cell_start[c]; i < cell_start[c + 1]; ++i) {
              const std::size_t k = cell_triangles[i];
              if (internal::BoxBoxDistance(tri_bounds[k].min(), tri_bounds[k].max(), v_lo, v_hi) >=
                  best) {
                continue;
              }
              const Eigen::Vector3i& t = shape.triangles[k];
              const double d =
                  internal::TriangleBoxDistance(p_W[t[0]], p_W[t[1]], p_W[t[2]], v_lo, v_hi);
              if (d < best || (d == 0.0 && !nearest_set)) {
                best = d;
                nearest_key = Eigen::Array3i(x, y, z);
                nearest_set = true;
              }
            }
          }
        }
      }
      if (nearest_set) {
        // Occupied, or space the map does not know (no node, or beyond the grid's box).
        Kind kind = geometry.outside_is_obstacle ? Kind::kUnknown : Kind::kStatic;
        if (world_->map() && grid.Contains(nearest_key[0], nearest_key[1], nearest_key[2])) {
          const octomap::OcTree& tree = world_->map()->octree();
          const octomap::OcTreeNode* node =
              tree.search(octomap::OcTreeKey(static_cast<octomap::key_type>(nearest_key[0]),
                                             static_cast<octomap::key_type>(nearest_key[1]),
                                             static_cast<octomap::key_type>(nearest_key[2])));
          if (node && node->getLogOdds() >= octomap::logodds(world_->occupancy_threshold())) {
            kind = Kind::kOccupied;
          } else if (node) {
            kind = Kind::kStatic;  // a voxel the map has free, set by a mesh's surface.
          }
        }
        out->kind = kind;
        out->distance = best;
        out->p_W = ((nearest_key - kKeyOrigin).cast<double>() + 0.5).matrix() * res;
      }
    }
  }
  // Static obstacles, as given (the snapshot holds boxes grown by the margin): boxes exactly, in
  // their frame; meshes checked as meshes through FCL's distance against the shape's BVH.
  const Scene& scene = world_->obstacles();
  for (const BoxObstacle& box : scene.boxes) {
    const Eigen::Vector3d half = box.size / 2;
    planner::Box3 grown = internal::TransformedBounds(planner::Box3(-half, half), box.X_WB);
    grown.min().array() -= best;
    grown.max().array() += best;
    if (!grown.intersects(bounds_W)) continue;
    const planner::Pose X_BW = box.X_WB.inverse();
    for (const Eigen::Vector3i& t : shape.triangles) {
      const double d = internal::TriangleBoxDistance(X_BW * p_W[t[0]], X_BW * p_W[t[1]],
                                                     X_BW * p_W[t[2]], -half, half);
      consider(d, Kind::kStatic, box.X_WB.translation());
    }
  }
  const std::size_t first_mesh = scene.boxes.size();
  for (std::size_t i = first_mesh; i < geometry.obstacles.size(); ++i) {
    const WorldSnapshot::Geometry::Obstacle& o = geometry.obstacles[i];
    planner::Box3 grown = o.bounds_W;
    grown.min().array() -= best;
    grown.max().array() += best;
    if (!grown.intersects(bounds_W)) continue;
    const std::shared_ptr<const ShapeBvhCache::Entry> entry = cache_->Get(shape_key, shape);
    fcl::DistanceRequestd request(/*enable_nearest_points=*/true);
    fcl::DistanceResultd result;
    const double d = fcl::distance(o.geometry.get(), o.X_WG, &entry->bvh, X_WO, request, result);
    consider(std::max(0.0, d), Kind::kStatic, result.nearest_points[0]);
  }
  return true;
}

}  // namespace deformd::perception
