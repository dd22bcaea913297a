#include "deformd/perception/world_snapshot.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "raster.h"
#include "world_geometry.h"

namespace deformd::perception {
namespace {

constexpr int kDepth = 16;
constexpr double kMaxDilationVoxels = 2e8;

std::uint64_t BlockLength(int level) { return std::uint64_t{1} << (3 * level); }

// Leaf key of a Morton code: bit 3b is x's bit b, 3b+1 y's, 3b+2 z's (OctoMap's child index has x
// in bit 0, y in bit 1, z in bit 2).
Eigen::Array3i DecodeMorton(std::uint64_t m) {
  Eigen::Array3i key(0, 0, 0);
  for (int b = 0; b < kDepth; ++b) {
    for (int a = 0; a < 3; ++a) key[a] |= static_cast<int>((m >> (3 * b + a)) & 1u) << b;
  }
  return key;
}

// Calls f(corner key, level) for the aligned blocks (cubes of 2^level voxels) that tile each
// interval, largest first.
template <typename F>
void ForEachBlock(const VoxelIntervals& intervals, F&& f) {
  for (auto [lo, hi] : intervals) {
    while (lo < hi) {
      int level = 0;
      while (level < kDepth && (lo & (BlockLength(level + 1) - 1)) == 0 &&
             hi - lo >= BlockLength(level + 1)) {
        ++level;
      }
      f(DecodeMorton(lo), level);
      lo += BlockLength(level);
    }
  }
}

planner::Box3 BlockBox(const Eigen::Array3i& key, int level, double resolution) {
  const Eigen::Vector3d min = (key - kKeyOrigin).cast<double>().matrix() * resolution;
  return planner::Box3(min, min + Eigen::Vector3d::Constant((1 << level) * resolution));
}

void CollectOccupied(const octomap::OcTree& tree, const octomap::OcTreeNode* node, int depth,
                     std::uint64_t code, float threshold, VoxelIntervals& out) {
  if (!tree.nodeHasChildren(node)) {
    if (node->getLogOdds() < threshold) return;
    const std::uint64_t length = BlockLength(kDepth - depth);
    if (!out.empty() && out.back().second == code) {
      out.back().second += length;
    } else {
      out.emplace_back(code, code + length);
    }
    return;
  }
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    CollectOccupied(tree, tree.getNodeChild(node, i), depth + 1,
                    code | (std::uint64_t{i} << (3 * (kDepth - 1 - depth))), threshold, out);
  }
}

VoxelIntervals TreeIntervals(const octomap::OcTree& tree, double occupancy_threshold) {
  VoxelIntervals out;
  if (tree.getRoot()) {
    CollectOccupied(tree, tree.getRoot(), 0, 0, octomap::logodds(occupancy_threshold), out);
  }
  return out;
}

// Occupies in `tree` every leaf voxel that comes within `margin` (m) of an occupied voxel of
// `intervals`: the voxels that meet the Minkowski sum of the occupied cubes and a ball.
void Dilate(const VoxelIntervals& intervals, double margin, float log_odds, octomap::OcTree& tree) {
  const double res = tree.getResolution();
  const double r_vox = margin / res;
  const int r = static_cast<int>(std::ceil(r_vox - 1e-9));
  const double r2 = r_vox * r_vox * (1 + 1e-12);
  auto gap = [](int i, int a0, int n) {
    return i < a0 ? a0 - i - 1 : (i >= a0 + n ? i - a0 - n : 0);
  };
  // A pruned block of a hostile or huge map would make this loop run for ever: bound the work.
  double work = 0;
  ForEachBlock(intervals, [&](const Eigen::Array3i&, int level) {
    work += std::pow((1 << level) + 2.0 * r, 3);
  });
  if (work > kMaxDilationVoxels) {
    throw std::runtime_error("dilating the map by the clearance margin would visit " +
                             std::to_string(work) + " voxels, more than the limit of " +
                             std::to_string(kMaxDilationVoxels));
  }
  ForEachBlock(intervals, [&](const Eigen::Array3i& k, int level) {
    const int n = 1 << level;
    for (int z = std::max(0, k[2] - r); z <= std::min(65535, k[2] + n - 1 + r); ++z) {
      const double gz = gap(z, k[2], n);
      for (int y = std::max(0, k[1] - r); y <= std::min(65535, k[1] + n - 1 + r); ++y) {
        const double gy = gap(y, k[1], n);
        for (int x = std::max(0, k[0] - r); x <= std::min(65535, k[0] + n - 1 + r); ++x) {
          const double gx = gap(x, k[0], n);
          if (gx * gx + gy * gy + gz * gz > r2) continue;
          tree.setNodeValue(octomap::OcTreeKey(static_cast<octomap::key_type>(x),
                                               static_cast<octomap::key_type>(y),
                                               static_cast<octomap::key_type>(z)),
                            log_odds, /*lazy_eval=*/true);
        }
      }
    }
  });
}

// The voxel bit grid of `intervals` (leaf keys), or an empty one when the intervals are empty or
// their key box spans more than VoxelGrid::kMaxVoxels.
// `grow` voxels are added on every side (within the key range).
WorldSnapshot::Geometry::VoxelGrid BuildGrid(const VoxelIntervals& intervals, int grow = 0) {
  WorldSnapshot::Geometry::VoxelGrid grid;
  if (intervals.empty()) return grid;
  Eigen::Array3i lo = Eigen::Array3i::Constant(std::numeric_limits<int>::max());
  Eigen::Array3i hi = Eigen::Array3i::Constant(std::numeric_limits<int>::min());
  ForEachBlock(intervals, [&](const Eigen::Array3i& key, int level) {
    lo = lo.min(key);
    hi = hi.max(key + (1 << level) - 1);
  });
  lo = (lo - grow).max(0);
  hi = (hi + grow).min(65535);
  const Eigen::Array3i dims = hi - lo + 1;
  if (dims.cast<double>().prod() > WorldSnapshot::Geometry::VoxelGrid::kMaxVoxels) return grid;
  grid.key_lo = lo;
  grid.dims = dims;
  grid.bits.assign((static_cast<std::size_t>(dims.cast<double>().prod()) + 63) / 64, 0u);
  ForEachBlock(intervals, [&](const Eigen::Array3i& k, int level) {
    const int n = 1 << level;
    for (int z = k[2]; z < k[2] + n; ++z) {
      for (int y = k[1]; y < k[1] + n; ++y) {
        for (int x = k[0]; x < k[0] + n; ++x) {
          grid.Set(x, y, z);
        }
      }
    }
  });
  return grid;
}

// Collects the leaves of `tree` as occupied and free intervals (Morton order, merged).
void CollectLeaves(const octomap::OcTree& tree, const octomap::OcTreeNode* node, int depth,
                   std::uint64_t code, float threshold, VoxelIntervals& occupied,
                   VoxelIntervals& free) {
  if (!tree.nodeHasChildren(node)) {
    VoxelIntervals& out = node->getLogOdds() < threshold ? free : occupied;
    const std::uint64_t length = BlockLength(kDepth - depth);
    if (!out.empty() && out.back().second == code) {
      out.back().second += length;
    } else {
      out.emplace_back(code, code + length);
    }
    return;
  }
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    CollectLeaves(tree, tree.getNodeChild(node, i), depth + 1,
                  code | (std::uint64_t{i} << (3 * (kDepth - 1 - depth))), threshold, occupied,
                  free);
  }
}

// The set voxels of `grid` as Morton intervals: the aligned cubes that meet the grid's box,
// visited in Morton order.
void GridIntervals(const WorldSnapshot::Geometry::VoxelGrid& grid, int level,
                   const Eigen::Array3i& corner, std::uint64_t code, VoxelIntervals& out) {
  const int n = 1 << level;
  if (((corner + (n - 1)) < grid.key_lo).any() || (corner >= grid.key_lo + grid.dims).any()) {
    return;
  }
  if (level == 0) {
    if (!grid.Occupied(corner[0], corner[1], corner[2])) return;
    if (!out.empty() && out.back().second == code) {
      ++out.back().second;
    } else {
      out.emplace_back(code, code + 1);
    }
    return;
  }
  const int h = n / 2;
  for (unsigned i = 0; i < 8; ++i) {
    const Eigen::Array3i child =
        corner + Eigen::Array3i((i & 1u) * h, ((i >> 1) & 1u) * h, ((i >> 2) & 1u) * h);
    GridIntervals(grid, level - 1, child, code | (std::uint64_t{i} << (3 * (level - 1))), out);
  }
}

// Every voxel of the grid's box that comes within r_vox voxels of a set voxel (the distance
// between the two cubes, as Dilate measures it), beyond the box everything being set when
// `outside_set`. Separable: the least squared gap over x, then y, then z, each a window of
// ceil(r_vox) voxels either side. O(voxels * r).
WorldSnapshot::Geometry::VoxelGrid DilateGrid(const WorldSnapshot::Geometry::VoxelGrid& raw,
                                              double r_vox, bool outside_set) {
  using Grid = WorldSnapshot::Geometry::VoxelGrid;
  const int r = static_cast<int>(std::ceil(r_vox - 1e-9));
  const float r2 = static_cast<float>(r_vox * r_vox * (1 + 1e-6));
  const int nx = raw.dims[0], ny = raw.dims[1], nz = raw.dims[2];
  const std::size_t n = static_cast<std::size_t>(nx) * ny * nz;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  auto gap2 = [](int d) {
    const int g = std::abs(d) - 1;
    return g > 0 ? static_cast<float>(g * g) : 0.0f;
  };
  auto at = [&](int x, int y, int z) { return (static_cast<std::size_t>(z) * ny + y) * nx + x; };
  std::vector<float> a(n), b(n);
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        float best = kInf;
        for (int d = -r; d <= r; ++d) {
          const int xx = x + d;
          const bool set = xx < 0 || xx >= nx ? outside_set
                                              : raw.Occupied(raw.key_lo[0] + xx, raw.key_lo[1] + y,
                                                             raw.key_lo[2] + z);
          if (set) best = std::min(best, gap2(d));
        }
        a[at(x, y, z)] = best;
      }
    }
  }
  const float beyond = outside_set ? 0.0f : kInf;
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        float best = kInf;
        for (int d = -r; d <= r; ++d) {
          const int yy = y + d;
          best = std::min(best, gap2(d) + (yy < 0 || yy >= ny ? beyond : a[at(x, yy, z)]));
        }
        b[at(x, y, z)] = best;
      }
    }
  }
  Grid out;
  out.key_lo = raw.key_lo;
  out.dims = raw.dims;
  out.bits.assign((n + 63) / 64, 0u);
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        float best = kInf;
        for (int d = -r; d <= r && best > r2; ++d) {
          const int zz = z + d;
          best = std::min(best, gap2(d) + (zz < 0 || zz >= nz ? beyond : b[at(x, y, zz)]));
        }
        if (best <= r2) out.Set(raw.key_lo[0] + x, raw.key_lo[1] + y, raw.key_lo[2] + z);
      }
    }
  }
  return out;
}

// The union of two interval sets.
VoxelIntervals Union(VoxelIntervals a, const VoxelIntervals& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  VoxelIntervals out;
  for (const auto& iv : a) {
    if (!out.empty() && iv.first <= out.back().second) {
      out.back().second = std::max(out.back().second, iv.second);
    } else {
      out.push_back(iv);
    }
  }
  return out;
}

// The part of box a outside box b, as at most six boxes.
std::vector<planner::Box3> BoxMinus(planner::Box3 a, const planner::Box3& b) {
  if (a.isEmpty()) return {};
  if (!a.intersects(b)) return {a};
  std::vector<planner::Box3> out;
  for (int i = 0; i < 3; ++i) {
    if (a.min()[i] < b.min()[i]) {
      planner::Box3 piece = a;
      piece.max()[i] = b.min()[i];
      out.push_back(piece);
      a.min()[i] = b.min()[i];
    }
    if (a.max()[i] > b.max()[i]) {
      planner::Box3 piece = a;
      piece.min()[i] = b.max()[i];
      out.push_back(piece);
      a.max()[i] = b.max()[i];
    }
  }
  return out;
}

// Unknown space as obstacle: the grid over the known leaves' key box grown by the margin and a
// voxel, every voxel set but the free leaves' (and the mesh surfaces set), then dilated.
void BuildUnknownAsObstacle(const OccupancyMap& map, const Scene& obstacles,
                            const SnapshotOptions& options, double margin, bool meshes_as_voxels,
                            WorldSnapshot::Geometry& geometry, VoxelIntervals& voxels) {
  using Grid = WorldSnapshot::Geometry::VoxelGrid;
  geometry.outside_is_obstacle = true;
  const octomap::OcTree& tree = map.octree();
  const double res = tree.getResolution();
  VoxelIntervals occupied, free;
  if (tree.getRoot()) {
    CollectLeaves(tree, tree.getRoot(), 0, 0, octomap::logodds(options.occupancy_threshold),
                  occupied, free);
  }
  if (occupied.empty() && free.empty()) return;  // nothing known: everything is an obstacle.
  Eigen::Array3i lo = Eigen::Array3i::Constant(std::numeric_limits<int>::max());
  Eigen::Array3i hi = Eigen::Array3i::Constant(std::numeric_limits<int>::min());
  auto extend = [&](const Eigen::Array3i& key, int level) {
    lo = lo.min(key);
    hi = hi.max(key + (1 << level) - 1);
  };
  ForEachBlock(occupied, extend);
  ForEachBlock(free, extend);
  const double r_vox = margin / res;
  const int grow = static_cast<int>(std::ceil(r_vox - 1e-9)) + 1;
  lo = (lo - grow).max(0);
  hi = (hi + grow).min(65535);
  const Eigen::Array3i dims = hi - lo + 1;
  if (dims.cast<double>().prod() > Grid::kMaxVoxels) {
    throw std::runtime_error(
        "with unknown space counted as occupied, the map's known bounds (grown by the clearance "
        "margin) span " +
        std::to_string(static_cast<std::uint64_t>(dims.cast<double>().prod())) +
        " voxels, more than the limit of " +
        std::to_string(static_cast<std::uint64_t>(Grid::kMaxVoxels)) +
        "; use a coarser map or unknown_space: free");
  }
  Grid raw;
  raw.key_lo = lo;
  raw.dims = dims;
  raw.bits.assign((static_cast<std::size_t>(dims.cast<double>().prod()) + 63) / 64, ~0ull);
  ForEachBlock(free, [&](const Eigen::Array3i& k, int level) {
    const int n = 1 << level;
    for (int z = k[2]; z < k[2] + n; ++z) {
      for (int y = k[1]; y < k[1] + n; ++y) {
        for (int x = k[0]; x < k[0] + n; ++x) raw.Clear(x, y, z);
      }
    }
  });
  if (meshes_as_voxels) {
    octomap::OcTree surface(res);
    for (const MeshObstacle& mesh : obstacles.meshes) {
      internal::RasteriseMesh(mesh, std::size_t{50'000'000}, surface);
    }
    surface.updateInnerOccupancy();
    ForEachBlock(TreeIntervals(surface, 0.5), [&](const Eigen::Array3i& k, int level) {
      const int n = 1 << level;
      for (int z = k[2]; z < k[2] + n; ++z) {
        for (int y = k[1]; y < k[1] + n; ++y) {
          for (int x = k[0]; x < k[0] + n; ++x) {
            if (raw.Contains(x, y, z)) raw.Set(x, y, z);
          }
        }
      }
    });
  }
  if (margin > 0) {
    geometry.grid = DilateGrid(raw, r_vox, /*outside_set=*/true);
    geometry.raw_grid = std::move(raw);
    geometry.raw_is_grid = false;
    geometry.exact_margin = margin;
  } else {
    geometry.grid = std::move(raw);
  }
  GridIntervals(geometry.grid, kDepth, Eigen::Array3i::Zero(), 0, voxels);
}

void CheckOptions(const SnapshotOptions& options) {
  DEFORMD_REQUIRE(options.occupancy_threshold > 0.0 && options.occupancy_threshold < 1.0,
                  "occupancy threshold " + std::to_string(options.occupancy_threshold) +
                      " out of range (0, 1)");
  DEFORMD_REQUIRE(options.clearance_margin >= 0.0 && std::isfinite(options.clearance_margin),
                  "clearance margin " + std::to_string(options.clearance_margin) +
                      " m must be a finite distance >= 0");
  DEFORMD_REQUIRE(options.clearance >= 0.0 && !(options.clearance > options.clearance_margin) &&
                      options.clearance_voxels >= 0.0 &&
                      options.clearance_margin_voxels >= options.clearance_voxels &&
                      std::isfinite(options.clearance_margin_voxels),
                  "clearance " + std::to_string(options.clearance) + " m + " +
                      std::to_string(options.clearance_voxels) +
                      " voxels must be >= 0 and at most the clearance margin " +
                      std::to_string(options.clearance_margin) + " m + " +
                      std::to_string(options.clearance_margin_voxels) + " voxels");
}

struct ObstacleKey {
  const void* mesh = nullptr;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  planner::Box3 bounds_W;
  bool operator==(const ObstacleKey& o) const {
    return mesh == o.mesh && size == o.size && pose == o.pose;
  }
};

// What the checker sees of the obstacles, for comparing two snapshots.
std::vector<ObstacleKey> ObstacleKeys(const Scene& scene, double margin) {
  std::vector<ObstacleKey> keys;
  for (const BoxObstacle& box : scene.boxes) {
    const Eigen::Vector3d size = box.size + Eigen::Vector3d::Constant(2 * margin);
    keys.push_back({nullptr, size, box.X_WB.matrix(),
                    internal::TransformedBounds(planner::Box3(-size / 2, size / 2), box.X_WB)});
  }
  for (const MeshObstacle& mesh : scene.meshes) {
    keys.push_back({mesh.mesh.get(), Eigen::Vector3d::Constant(margin), mesh.X_WM.matrix(),
                    internal::TransformedBounds(mesh.mesh->bounds, mesh.X_WM)});
  }
  return keys;
}

}  // namespace

WorldSnapshot::~WorldSnapshot() = default;

std::uint64_t WorldSnapshot::num_occupied_voxels() const {
  std::uint64_t n = 0;
  for (const auto& [lo, hi] : voxels_) n += hi - lo;
  return n;
}

VoxelIntervals OccupiedVoxelIntervals(const OccupancyMap& map, double occupancy_threshold) {
  return TreeIntervals(map.octree(), occupancy_threshold);
}

namespace {

// The voxels in a and not b (when a_only) and in b and not a (when b_only), by one sweep over both
// sets' interval ends.
VoxelIntervals OneSided(const VoxelIntervals& a, const VoxelIntervals& b, bool a_only,
                        bool b_only) {
  constexpr std::uint64_t kEnd = std::numeric_limits<std::uint64_t>::max();
  auto endpoint = [](const VoxelIntervals& v, std::size_t k) {
    return k % 2 == 0 ? v[k / 2].first : v[k / 2].second;
  };
  const std::size_t na = 2 * a.size(), nb = 2 * b.size();
  std::size_t ia = 0, ib = 0;
  bool in_a = false, in_b = false, in_x = false;
  std::uint64_t start = 0;
  VoxelIntervals out;
  while (ia < na || ib < nb) {
    // Outside both sets, equal intervals cancel: skip runs of them without the sweep (maps that
    // changed a little are mostly such runs).
    if (!in_a && !in_b) {
      std::size_t i = ia / 2, j = ib / 2;
      while (i < a.size() && j < b.size() && a[i] == b[j]) ++i, ++j;
      ia = 2 * i;
      ib = 2 * j;
      if (ia >= na && ib >= nb) break;
    }
    const std::uint64_t p =
        std::min(ia < na ? endpoint(a, ia) : kEnd, ib < nb ? endpoint(b, ib) : kEnd);
    if (ia < na && endpoint(a, ia) == p) in_a = !in_a, ++ia;
    if (ib < nb && endpoint(b, ib) == p) in_b = !in_b, ++ib;
    const bool x = (a_only && in_a && !in_b) || (b_only && in_b && !in_a);
    if (x && !in_x) {
      start = p;
    } else if (!x && in_x) {
      if (!out.empty() && out.back().second == start) {
        out.back().second = p;
      } else {
        out.emplace_back(start, p);
      }
    }
    in_x = x;
  }
  return out;
}

}  // namespace

VoxelIntervals SymmetricDifference(const VoxelIntervals& a, const VoxelIntervals& b) {
  return OneSided(a, b, true, true);
}

VoxelIntervals Difference(const VoxelIntervals& a, const VoxelIntervals& b) {
  return OneSided(a, b, true, false);
}

std::vector<planner::Box3> IntervalsToBoxes(const VoxelIntervals& intervals, double resolution) {
  std::vector<planner::Box3> boxes;
  ForEachBlock(intervals, [&](const Eigen::Array3i& key, int level) {
    boxes.push_back(BlockBox(key, level, resolution));
  });
  return boxes;
}

std::shared_ptr<const WorldSnapshot> WorldSnapshot::Empty(const SnapshotOptions& options) {
  CheckOptions(options);
  std::shared_ptr<WorldSnapshot> snapshot(new WorldSnapshot());
  snapshot->options_ = options;
  snapshot->margin_ = options.clearance_margin;
  snapshot->clearance_ = options.clearance;
  auto geometry = std::make_unique<Geometry>();
  geometry->outside_is_obstacle = options.unknown_is_occupied;
  snapshot->geometry_ = std::move(geometry);
  return snapshot;
}

namespace {

void CheckObstacles(const Scene& obstacles) {
  for (const BoxObstacle& box : obstacles.boxes) {
    DEFORMD_REQUIRE(
        box.size.allFinite() && (box.size.array() >= 0).all() && box.X_WB.matrix().allFinite(),
        "a box obstacle has a negative or non-finite size or pose");
  }
  for (const MeshObstacle& mesh : obstacles.meshes) {
    DEFORMD_REQUIRE(mesh.mesh, "a mesh obstacle has no mesh");
    internal::CheckTriangles(*mesh.mesh, "a mesh obstacle");
  }
}

// Static obstacles: boxes grown by the margin, meshes exactly (without margin; with one they are
// voxels already).
void AddStaticObstacles(const Scene& obstacles, double margin, bool meshes_as_voxels,
                        WorldSnapshot::Geometry& geometry) {
  using Obstacle = WorldSnapshot::Geometry::Obstacle;
  for (const BoxObstacle& box : obstacles.boxes) {
    const Eigen::Vector3d size = box.size + Eigen::Vector3d::Constant(2 * margin);
    Obstacle o;
    o.geometry = std::make_shared<fcl::Boxd>(size);
    o.X_WG = box.X_WB;
    o.bounds_W = internal::TransformedBounds(planner::Box3(-size / 2, size / 2), box.X_WB);
    geometry.obstacles.push_back(std::move(o));
  }
  if (meshes_as_voxels) return;
  for (const MeshObstacle& mesh : obstacles.meshes) {
    auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    std::vector<fcl::Triangle> triangles;
    triangles.reserve(mesh.mesh->triangles.size());
    for (const Eigen::Vector3i& t : mesh.mesh->triangles) triangles.emplace_back(t[0], t[1], t[2]);
    bvh->beginModel(static_cast<int>(triangles.size()),
                    static_cast<int>(mesh.mesh->vertices.size()));
    bvh->addSubModel(mesh.mesh->vertices, triangles);
    bvh->endModel();
    Obstacle o;
    o.geometry = std::move(bvh);
    o.X_WG = mesh.X_WM;
    o.bounds_W = internal::TransformedBounds(mesh.mesh->bounds, mesh.X_WM);
    geometry.obstacles.push_back(std::move(o));
  }
}

// Unknown space as obstacle: where the grid's box moved, the space beyond one box and inside the
// other changed too (re-opened both ways: a superset of what changed is safe). `then` is the
// previous snapshot's geometry (null without one), `before` its voxels at `before_res`.
void AddGridBoxChanges(const WorldSnapshot::Geometry* then, double before_res,
                       const VoxelIntervals& before, const WorldSnapshot::Geometry& now,
                       double now_res, bool new_domain, planner::ChangedRegion& changed) {
  using Grid = WorldSnapshot::Geometry::VoxelGrid;
  auto box_of = [](const Grid& g, double res) {
    planner::Box3 b;
    if (!g.empty()) {
      b = BlockBox(g.key_lo, 0, res);
      b.extend(BlockBox(g.key_lo + g.dims - 1, 0, res));
    }
    return b;
  };
  static const Grid kNoGrid;
  const Grid& then_grid = then ? then->grid : kNoGrid;
  const planner::Box3 then_box = box_of(then_grid, before_res);
  const planner::Box3 now_box = box_of(now.grid, now_res);
  const bool same = then && then->outside_is_obstacle && now.outside_is_obstacle &&
                    before_res == now_res && (then_grid.key_lo == now.grid.key_lo).all() &&
                    (then_grid.dims == now.grid.dims).all();
  if (same) return;
  if (!new_domain) {
    // The grid's box moved: inside both, the voxels' difference; inside one box only, beyond the
    // other, anything may have changed.
    std::vector<planner::Box3> slabs = BoxMinus(then_box, now_box);
    const std::vector<planner::Box3> more = BoxMinus(now_box, then_box);
    slabs.insert(slabs.end(), more.begin(), more.end());
    changed.filled.insert(changed.filled.end(), slabs.begin(), slabs.end());
    changed.freed.insert(changed.freed.end(), slabs.begin(), slabs.end());
    return;
  }
  for (const planner::Box3& b : {then_box, now_box}) {
    if (b.isEmpty()) continue;
    changed.filled.push_back(b);
    changed.freed.push_back(b);
  }
  if (then && !then->outside_is_obstacle) {
    const std::vector<planner::Box3> gone = IntervalsToBoxes(before, before_res);
    changed.freed.insert(changed.freed.end(), gone.begin(), gone.end());
  }
}

// Obstacles that came (filled) or went (freed) between `then` at `then_margin` and `now`.
void AddObstacleChanges(const Scene& now_obstacles, double now_margin, const Scene* then_obstacles,
                        double then_margin, planner::ChangedRegion& changed) {
  const std::vector<ObstacleKey> now = ObstacleKeys(now_obstacles, now_margin);
  const std::vector<ObstacleKey> then =
      then_obstacles ? ObstacleKeys(*then_obstacles, then_margin) : std::vector<ObstacleKey>();
  auto contains = [](const std::vector<ObstacleKey>& v, const ObstacleKey& k) {
    for (const ObstacleKey& o : v) {
      if (o == k) return true;
    }
    return false;
  };
  for (const ObstacleKey& k : now) {
    if (!contains(then, k)) changed.filled.push_back(k.bounds_W);
  }
  for (const ObstacleKey& k : then) {
    if (!contains(now, k)) changed.freed.push_back(k.bounds_W);
  }
}

}  // namespace

// With unknown space as obstacle, the grid of everything the map does not know free.
void WorldSnapshot::BuildUnknownAsObstacleVoxels(const std::optional<OccupancyMap>& map,
                                                 const Scene& obstacles, bool meshes_as_voxels,
                                                 Geometry& geometry) {
  geometry.outside_is_obstacle = true;
  if (map) {
    resolution_ = map->resolution();
    geometry.octree = map->shared_octree();
    BuildUnknownAsObstacle(*map, obstacles, options_, margin_, meshes_as_voxels, geometry, voxels_);
    if (geometry.exact_margin > 0) {
      GridIntervals(geometry.raw_grid, kDepth, Eigen::Array3i::Zero(), 0, raw_voxels_);
    }
  }
  // Beyond the grid everything is an obstacle: no quick reject by bounds.
  const Eigen::Vector3d far = Eigen::Vector3d::Constant(1e9);
  map_bounds_ = planner::Box3(-far, far);
}

// The map as decoded, or its dilation (with the meshes rasterised in) under a margin.
void WorldSnapshot::BuildKnownVoxels(const std::optional<OccupancyMap>& map, const Scene& obstacles,
                                     bool meshes_as_voxels, Geometry& geometry) {
  const double margin = margin_;
  resolution_ = map ? map->resolution() : margin;
  VoxelIntervals raw;
  if (margin == 0) {
    DEFORMD_DEMAND(map.has_value(), "without a margin only a map has voxels");
    geometry.octree = map->shared_octree();
    voxels_ = TreeIntervals(*geometry.octree, options_.occupancy_threshold);
  } else {
    if (map) raw = TreeIntervals(map->octree(), options_.occupancy_threshold);
    if (meshes_as_voxels) {
      octomap::OcTree surface(resolution_);
      for (const MeshObstacle& mesh : obstacles.meshes) {
        internal::RasteriseMesh(mesh, std::size_t{50'000'000}, surface);
      }
      surface.updateInnerOccupancy();
      raw = Union(std::move(raw), TreeIntervals(surface, 0.5));
    }
    // Dilated on the voxel grid grown by the margin (O(voxels)); through the octree, voxel by
    // voxel, only for a map the grid cannot hold.
    const double r_vox = margin / resolution_;
    Geometry::VoxelGrid raw_grid = BuildGrid(raw, static_cast<int>(std::ceil(r_vox - 1e-9)) + 1);
    if (!raw_grid.empty() || raw.empty()) {
      if (!raw_grid.empty()) {
        geometry.grid = DilateGrid(raw_grid, r_vox, /*outside_set=*/false);
        GridIntervals(geometry.grid, kDepth, Eigen::Array3i::Zero(), 0, voxels_);
      }
      geometry.raw_grid = std::move(raw_grid);
      geometry.raw_is_grid = false;
      geometry.exact_margin = margin;
      geometry.octree = map ? map->shared_octree() : nullptr;
    } else {
      auto dilated = std::make_shared<octomap::OcTree>(resolution_);
      const float occupied = std::max(dilated->getClampingThresMaxLog(),
                                      octomap::logodds(options_.occupancy_threshold));
      Dilate(raw, margin, occupied, *dilated);
      dilated->updateInnerOccupancy();
      dilated->prune();
      voxels_ = TreeIntervals(*dilated, options_.occupancy_threshold);
      geometry.octree = std::move(dilated);
      geometry.raw_is_grid = false;  // no undilated grid: nothing is measured.
    }
  }
  // FCL's traversal: of the map itself without a margin, of the dilated octree when the grid
  // could not hold the map (under a margin the grid answers exactly otherwise).
  if (!voxels_.empty() && geometry.octree && geometry.exact_margin == 0) {
    auto fcl_octree = std::make_shared<fcl::OcTreed>(geometry.octree);
    fcl_octree->setOccupancyThres(options_.occupancy_threshold);
    geometry.fcl_octree = std::move(fcl_octree);
  }
  ForEachBlock(voxels_, [&](const Eigen::Array3i& key, int level) {
    map_bounds_.extend(BlockBox(key, level, resolution_));
  });
  if (geometry.exact_margin == 0) geometry.grid = BuildGrid(voxels_);
  if (margin > 0) raw_voxels_ = std::move(raw);
}

// Changed region: leaf voxels whose occupancy flipped, plus the bounds of obstacles that came or
// went.
void WorldSnapshot::FindChanges(const WorldSnapshot* previous, const Scene& obstacles,
                                const Geometry& geometry) {
  planner::ChangedRegion& changed = changed_;
  changed.from_version = previous ? previous->version_ : 0;
  changed.to_version = version_;
  static const VoxelIntervals kNone;
  // Under an exact margin the checker tests the undilated voxels: what changed is theirs, and
  // a filled voxel reaches every shape within the margin of it (its box grows by the margin).
  const VoxelIntervals& now_voxels = geometry.exact_margin > 0 ? raw_voxels_ : voxels_;
  const VoxelIntervals& before =
      !previous
          ? kNone
          : (previous->geometry_->exact_margin > 0 ? previous->raw_voxels_ : previous->voxels_);
  const double before_res = previous ? previous->resolution_ : 0.0;
  const bool same_test =
      !previous || (previous->geometry_->exact_margin > 0) == (geometry.exact_margin > 0);
  // Unknown space as obstacle, and the grid's box new or moved: the boxes of AddGridBoxChanges
  // say it all (the voxels, counting unknown space, would be millions of boxes).
  const bool new_domain =
      geometry.outside_is_obstacle &&
      (!previous || !previous->geometry_->outside_is_obstacle || before_res != resolution_ ||
       previous->geometry_->grid.empty() || geometry.grid.empty());
  if (new_domain) {
    // filled and freed: the old and new grid boxes, added below.
  } else if (same_test && (before.empty() || now_voxels.empty() || before_res == resolution_)) {
    const double res = before.empty() ? resolution_ : before_res;
    changed.filled = IntervalsToBoxes(Difference(now_voxels, before), res);
    changed.freed = IntervalsToBoxes(Difference(before, now_voxels), res);
  } else {  // a new grid or test: the old map's voxels went, the new map's came
    changed.freed = IntervalsToBoxes(before, before_res);
    changed.filled = IntervalsToBoxes(now_voxels, resolution_);
  }
  if (geometry.outside_is_obstacle || (previous && previous->geometry_->outside_is_obstacle)) {
    AddGridBoxChanges(previous ? previous->geometry_.get() : nullptr, before_res, before, geometry,
                      resolution_, new_domain, changed);
  }
  if (geometry.exact_margin > 0) {
    for (planner::Box3& b : changed.filled) {
      b.min().array() -= geometry.exact_margin;
      b.max().array() += geometry.exact_margin;
    }
  }
  AddObstacleChanges(obstacles, margin_, previous ? &previous->obstacles_ : nullptr,
                     previous ? previous->margin_ : 0.0, changed);
  changed.boxes = changed.filled;
  changed.boxes.insert(changed.boxes.end(), changed.freed.begin(), changed.freed.end());
  changed.sided = true;
}

std::shared_ptr<const WorldSnapshot> WorldSnapshot::Build(std::optional<OccupancyMap> map,
                                                          Scene obstacles,
                                                          const SnapshotOptions& options,
                                                          const WorldSnapshot* previous) {
  CheckOptions(options);
  CheckObstacles(obstacles);
  std::shared_ptr<WorldSnapshot> snapshot(new WorldSnapshot());
  snapshot->version_ = previous ? previous->version_ + 1 : 1;
  snapshot->options_ = options;
  auto geometry = std::make_unique<Geometry>();
  // Per-voxel parts follow the map in force (without one, nothing is voxelised by them).
  const double voxel = map ? map->resolution() : 0.0;
  const double margin = options.clearance_margin + options.clearance_margin_voxels * voxel;
  snapshot->margin_ = margin;
  snapshot->clearance_ = options.clearance + options.clearance_voxels * voxel;
  const bool meshes_as_voxels = margin > 0 && !obstacles.meshes.empty();
  if (options.unknown_is_occupied) {
    snapshot->BuildUnknownAsObstacleVoxels(map, obstacles, meshes_as_voxels, *geometry);
  } else if (map || meshes_as_voxels) {
    snapshot->BuildKnownVoxels(map, obstacles, meshes_as_voxels, *geometry);
  }
  geometry->grid.BuildBricks();
  geometry->raw_grid.BuildBricks();
  AddStaticObstacles(obstacles, margin, meshes_as_voxels, *geometry);
  snapshot->occupied_bounds_ = snapshot->map_bounds_;
  for (const Geometry::Obstacle& o : geometry->obstacles)
    snapshot->occupied_bounds_.extend(o.bounds_W);
  snapshot->FindChanges(previous, obstacles, *geometry);
  snapshot->map_ = std::move(map);
  snapshot->obstacles_ = std::move(obstacles);
  snapshot->geometry_ = std::move(geometry);
  return snapshot;
}

WorldState::WorldState(SnapshotOptions options, DecodeLimits limits)
    : WorldState(std::vector<SnapshotOptions>{options}, limits) {}

WorldState::WorldState(std::vector<SnapshotOptions> variants, DecodeLimits limits)
    : options_(std::move(variants)), limits_(limits) {
  DEFORMD_REQUIRE(!options_.empty(), "a world state needs at least one variant");
  for (const SnapshotOptions& o : options_) current_.push_back(WorldSnapshot::Empty(o));
}

std::shared_ptr<const WorldSnapshot> WorldState::current(std::size_t variant) const {
  std::lock_guard<std::mutex> lock(current_mutex_);
  return current_.at(variant);
}

WorldState::UpdateResult WorldState::Publish(std::optional<OccupancyMap> map,
                                             std::optional<Scene> obstacles,
                                             double decode_seconds) {
  std::lock_guard<std::mutex> lock(update_mutex_);
  std::vector<std::shared_ptr<const WorldSnapshot>> previous;
  {
    std::lock_guard<std::mutex> read(current_mutex_);
    previous = current_;
  }
  UpdateResult result;
  result.decode_seconds = decode_seconds;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    std::vector<std::shared_ptr<const WorldSnapshot>> next;
    for (std::size_t i = 0; i < options_.size(); ++i) {
      next.push_back(WorldSnapshot::Build(map ? map : previous[i]->map(),
                                          obstacles ? *obstacles : previous[i]->obstacles(),
                                          options_[i], previous[i].get()));
    }
    result.accepted = true;
    result.version = next.front()->version();
    std::lock_guard<std::mutex> swap(current_mutex_);
    current_ = std::move(next);
  } catch (const std::exception& e) {
    result.error = e.what();
    result.version = previous.front()->version();
  }
  result.build_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

WorldState::UpdateResult WorldState::PublishDecoded(DecodeResult decoded) {
  if (!decoded.ok()) {
    UpdateResult result;
    result.error = std::move(decoded.error);
    result.version = current()->version();
    result.decode_seconds = decoded.decode_seconds;
    return result;
  }
  return Publish(std::move(decoded.map), std::nullopt, decoded.decode_seconds);
}

WorldState::UpdateResult WorldState::UpdateFromMessage(std::string_view id, double resolution,
                                                       bool binary, std::string_view data) {
  return PublishDecoded(DecodeOctomapMessage(id, resolution, binary, data, limits_));
}

WorldState::UpdateResult WorldState::UpdateFromFile(const std::string& path) {
  return PublishDecoded(ReadOctomapFile(path, limits_));
}

WorldState::UpdateResult WorldState::UpdateMap(OccupancyMap map) {
  return Publish(std::move(map), std::nullopt, 0.0);
}

WorldState::UpdateResult WorldState::SetObstacles(Scene obstacles) {
  return Publish(std::nullopt, std::move(obstacles), 0.0);
}

}  // namespace deformd::perception
