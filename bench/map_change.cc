#include "map_change.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>

#include "deformd/planner/roadmap/placement.h"

namespace deformd::bench {
namespace {

std::uint64_t PackKey(const octomap::OcTreeKey& k) {
  return (std::uint64_t{k[0]} << 32) | (std::uint64_t{k[1]} << 16) | std::uint64_t{k[2]};
}
octomap::OcTreeKey UnpackKey(std::uint64_t v) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(v >> 32),
                            static_cast<octomap::key_type>((v >> 16) & 0xffff),
                            static_cast<octomap::key_type>(v & 0xffff));
}

}  // namespace

ChangedMap ChangeMapNear(const perception::OccupancyMap& map, double fraction,
                         const std::vector<Eigen::Vector3d>& near, double inner, double band,
                         const planner::Box3& limits, bool cluster, std::uint64_t seed) {
  if (!(fraction > 0.0 && fraction <= 1.0)) {
    throw std::invalid_argument("map change: the fraction must be in (0, 1]");
  }
  if (near.empty())
    throw std::invalid_argument("map change: no path points to change the map near");
  if (!(band > 0.0) || !(inner >= 0.0) || inner > band) {
    throw std::invalid_argument("map change: need 0 <= inner <= band and band > 0");
  }
  auto tree = std::make_shared<octomap::OcTree>(map.octree());
  tree->expand();  // every occupied leaf at the finest depth, so voxels count alike.
  const double res = tree->getResolution();

  // Voxel distance (26-connected steps) from the path, by a breadth-first search over a dense grid
  // spanning `limits` grown by the band and a voxel (so walls just outside it count too).
  const Eigen::Vector3d lo = limits.min() - Eigen::Vector3d::Constant(band + res);
  const Eigen::Vector3d hi = limits.max() + Eigen::Vector3d::Constant(band + res);
  const octomap::OcTreeKey k0 = tree->coordToKey(lo.x(), lo.y(), lo.z());
  const octomap::OcTreeKey k1 = tree->coordToKey(hi.x(), hi.y(), hi.z());
  const int nx = k1[0] - k0[0] + 1, ny = k1[1] - k0[1] + 1, nz = k1[2] - k0[2] + 1;
  if (static_cast<double>(nx) * ny * nz > 5e7) {
    throw std::invalid_argument(
        "map change: the workspace spans too many voxels for the change grid");
  }
  constexpr std::uint16_t kFar = 0xffff;
  auto index = [&](int x, int y, int z) { return (static_cast<std::size_t>(z) * ny + y) * nx + x; };
  // Breadth-first voxel distances from the voxels holding `sources`.
  auto field = [&](const std::vector<Eigen::Vector3d>& sources) {
    std::vector<std::uint16_t> dist(static_cast<std::size_t>(nx) * ny * nz, kFar);
    std::vector<std::array<int, 3>> frontier;
    for (const auto& q : sources) {
      const octomap::OcTreeKey k = tree->coordToKey(q.x(), q.y(), q.z());
      const int x = k[0] - k0[0], y = k[1] - k0[1], z = k[2] - k0[2];
      if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
      if (dist[index(x, y, z)] == 0) continue;
      dist[index(x, y, z)] = 0;
      frontier.push_back({x, y, z});
    }
    for (std::uint16_t d = 1; !frontier.empty() && d < kFar; ++d) {
      std::vector<std::array<int, 3>> next;
      for (const auto& [x, y, z] : frontier) {
        for (int dx = -1; dx <= 1; ++dx) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dz = -1; dz <= 1; ++dz) {
              const int a = x + dx, b = y + dy, c = z + dz;
              if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
              std::uint16_t& v = dist[index(a, b, c)];
              if (v != kFar) continue;
              v = d;
              next.push_back({a, b, c});
            }
          }
        }
      }
      frontier.swap(next);
    }
    return dist;
  };
  std::mt19937_64 rng(seed);
  const std::vector<std::uint16_t> dist = field(near);
  // Clustered: ranked by the distance from one point of the path drawn by the seed.
  const std::vector<std::uint16_t> rank =
      cluster ? field({near[std::uniform_int_distribution<std::size_t>(0, near.size() - 1)(rng)]})
              : dist;
  auto rank_of = [&](const octomap::OcTreeKey& k) -> std::uint16_t {
    const int x = k[0] - k0[0], y = k[1] - k0[1], z = k[2] - k0[2];
    if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return kFar;
    return rank[index(x, y, z)];
  };

  struct Voxel {
    std::uint64_t key;
    std::uint16_t distance;
  };
  std::vector<Voxel> occupied;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    occupied.push_back({PackKey(it.getKey()), rank_of(it.getKey())});
  }
  ChangedMap out{map, occupied.size(), 0, 0};
  const auto n = static_cast<std::size_t>(
      std::max(1.0, std::round(fraction * static_cast<double>(occupied.size()))));
  const std::size_t n_free = n / 2, n_fill = n - n_free;

  // Occupied -> free: drawn among the 3n/2 occupied voxels nearest the path (or the point).
  std::sort(occupied.begin(), occupied.end(), [](const Voxel& a, const Voxel& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.key < b.key;
  });
  occupied.resize(std::min(occupied.size(), 3 * n_free - n_free / 2));
  std::shuffle(occupied.begin(), occupied.end(), rng);
  for (std::size_t i = 0; i < std::min(n_free, occupied.size()); ++i) {
    tree->setNodeValue(UnpackKey(occupied[i].key), tree->getClampingThresMinLog(), true);
    ++out.freed;
  }

  // Free or unknown -> occupied: drawn among the voxels inside `limits` whose distance from the
  // path is in [inner, band].
  const auto d_in = static_cast<std::uint16_t>(std::ceil(inner / res - 1e-9));
  const auto d_out =
      static_cast<std::uint16_t>(std::max<double>(d_in, std::floor(band / res + 1e-9)));
  std::vector<Voxel> candidates;
  for (int z = 0; z < nz; ++z) {
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        const std::uint16_t d = dist[index(x, y, z)];
        if (d < d_in || d > d_out) continue;
        const octomap::OcTreeKey k(static_cast<octomap::key_type>(k0[0] + x),
                                   static_cast<octomap::key_type>(k0[1] + y),
                                   static_cast<octomap::key_type>(k0[2] + z));
        const octomap::point3d c = tree->keyToCoord(k);
        if (!limits.contains(Eigen::Vector3d(c.x(), c.y(), c.z()))) continue;
        const octomap::OcTreeNode* node = tree->search(k);
        if (node != nullptr && tree->isNodeOccupied(node)) continue;
        candidates.push_back({PackKey(k), rank[index(x, y, z)]});
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Voxel& a, const Voxel& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.key < b.key;
  });
  if (cluster) candidates.resize(std::min(candidates.size(), 3 * n_fill - n_fill / 2));
  std::shuffle(candidates.begin(), candidates.end(), rng);
  for (std::size_t i = 0; i < std::min(n_fill, candidates.size()); ++i) {
    tree->setNodeValue(UnpackKey(candidates[i].key), tree->getClampingThresMaxLog(), true);
    ++out.filled;
  }
  tree->updateInnerOccupancy();
  tree->prune();
  out.map =
      perception::OccupancyMap(std::shared_ptr<const octomap::OcTree>(std::move(tree)), map.id());
  return out;
}

std::vector<Eigen::Vector3d> PathSurfacePoints(const planner::PlannedPath& path,
                                               const planner::ElasticModel& model, double spacing) {
  std::vector<Eigen::Vector3d> all;
  auto add = [&](const planner::Shape& shape, const planner::Pose& X) {
    for (const auto& s : shape.samples) all.push_back(X * s);
    for (const auto& v : shape.vertices) all.push_back(X * v);
    for (const auto& t : shape.triangles) {
      all.push_back(X *
                    ((shape.vertices[t[0]] + shape.vertices[t[1]] + shape.vertices[t[2]]) / 3.0));
    }
  };
  for (const auto& seg : path.segments) {
    if (seg.states.empty()) continue;
    if (seg.kind == planner::PathSegment::Kind::kRigid) {
      const planner::Shape shape = model.ComputeShape(seg.states.front().x);
      const planner::Pose& Xa = seg.states.front().X_WO;
      const planner::Pose& Xb = seg.states.back().X_WO;
      const int steps = std::max(
          1, static_cast<int>(std::ceil(
                 planner::RigidMotionBound(Xa, Xb, planner::ShapeRadius(shape)) / spacing)));
      for (int i = 0; i <= steps; ++i) {
        add(shape, planner::InterpolatePlacement(Xa, Xb, static_cast<double>(i) / steps));
      }
    } else {
      for (const auto& st : seg.states) add(model.ComputeShape(st.x), st.X_WO);
    }
  }
  return all;
}

}  // namespace deformd::bench
