// Private to perception/: the FCL objects of one world snapshot, built once and only read after.
#pragma once

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "deformd/perception/world_snapshot.h"

namespace deformd::perception {

constexpr int kKeyOrigin = 32768;  // OctoMap's key of the voxel at coordinate 0 (tree_max_val).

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

  // The occupied leaf voxels (those of `octree` the checker counts) as one bit per voxel over the
  // box of OctoMap keys [key_lo, key_lo + dims): the checker's own broad phase, which visits only
  // the voxels a triangle's bounds cover. Empty when nothing is occupied or when the box would
  // hold more than kMaxVoxels (then the checker traverses the octree through FCL).
  struct VoxelGrid {
    static constexpr double kMaxVoxels = double{1 << 27};  // 16 MB of bits.
    static constexpr int kBrick = 4;                       // voxels a side of a brick.
    Eigen::Array3i key_lo = Eigen::Array3i::Zero();
    Eigen::Array3i dims = Eigen::Array3i::Zero();
    std::vector<std::uint64_t> bits;
    // One bit per brick of kBrick^3 voxels (counted from key_lo): set when a voxel in it may be
    // set. Built by BuildBricks once the bits are; Set keeps it, Clear leaves it set (so it
    // stays a superset). Empty: not built, every brick may hold one.
    Eigen::Array3i brick_dims = Eigen::Array3i::Zero();
    std::vector<std::uint64_t> bricks;
    bool empty() const { return bits.empty(); }
    // The key box in W, for voxels of `resolution` m.
    planner::Box3 BoundsW(double resolution) const {
      const Eigen::Vector3d lo = (key_lo - kKeyOrigin).cast<double>().matrix() * resolution;
      return planner::Box3(lo, lo + dims.cast<double>().matrix() * resolution);
    }
    // @pre the key lies in the box.
    bool Occupied(int x, int y, int z) const {
      const std::size_t i = Index(x, y, z);
      return (bits[i >> 6] >> (i & 63)) & 1u;
    }
    // @pre the key lies in the box.
    void Set(int x, int y, int z) {
      const std::size_t i = Index(x, y, z);
      bits[i >> 6] |= std::uint64_t{1} << (i & 63);
      if (!bricks.empty()) SetBrick(x, y, z);
    }
    // Marks the bricks that hold a set voxel: row by row, a brick already marked is passed over
    // and an unmarked one costs a search for the row's next set voxel (64 voxels a word), so a
    // grid costs its rows plus its bricks, not its set voxels.
    void BuildBricks() {
      bricks.clear();
      if (empty()) return;
      brick_dims = (dims + kBrick - 1) / kBrick;
      bricks.assign((static_cast<std::size_t>(brick_dims.cast<double>().prod()) + 63) / 64, 0u);
      const int x_last = key_lo[0] + dims[0] - 1;
      for (int z = key_lo[2]; z < key_lo[2] + dims[2]; ++z) {
        const int bz = (z - key_lo[2]) / kBrick;
        for (int y = key_lo[1]; y < key_lo[1] + dims[1]; ++y) {
          const int by = (y - key_lo[1]) / kBrick;
          for (int x = key_lo[0]; x <= x_last;) {
            const int bx = (x - key_lo[0]) / kBrick;
            const int brick_end = std::min(key_lo[0] + (bx + 1) * kBrick - 1, x_last);
            const std::size_t n = BrickIndex(bx, by, bz);
            if ((bricks[n >> 6] >> (n & 63)) & 1u) {
              x = brick_end + 1;
              continue;
            }
            const int next = NextOccupied(x, y, z, x_last);
            if (next > x_last) break;
            if (next <= brick_end) {
              bricks[n >> 6] |= std::uint64_t{1} << (n & 63);
              x = brick_end + 1;
            } else {
              x = key_lo[0] + (next - key_lo[0]) / kBrick * kBrick;  // the brick holding it.
            }
          }
        }
      }
    }
    // Whether a voxel of keys [lo, hi] (inclusive, within the box) may be set: false only when
    // no brick they meet holds one.
    bool MayHoldSet(const Eigen::Array3i& lo, const Eigen::Array3i& hi) const {
      if (bricks.empty()) return true;
      const Eigen::Array3i a = (lo - key_lo) / kBrick, b = (hi - key_lo) / kBrick;
      for (int k = a[2]; k <= b[2]; ++k) {
        for (int j = a[1]; j <= b[1]; ++j) {
          for (int i = a[0]; i <= b[0]; ++i) {
            const std::size_t n = BrickIndex(i, j, k);
            if ((bricks[n >> 6] >> (n & 63)) & 1u) return true;
          }
        }
      }
      return false;
    }
    // @pre the key lies in the box.
    void Clear(int x, int y, int z) {
      const std::size_t i = Index(x, y, z);
      bits[i >> 6] &= ~(std::uint64_t{1} << (i & 63));
    }
    // The first occupied x in [x, x_last] of the row (y, z), or x_last + 1 when there is none:
    // the row's bits are consecutive, so empty runs are skipped 64 voxels at a time.
    // @pre (x, y, z) and (x_last, y, z) lie in the box, x <= x_last.
    int NextOccupied(int x, int y, int z, int x_last) const {
      const std::size_t first = Index(x, y, z), last = first + static_cast<std::size_t>(x_last - x);
      std::size_t w = first >> 6;
      std::uint64_t word = bits[w] & (~std::uint64_t{0} << (first & 63));
      while (word == 0) {
        if (++w > (last >> 6)) return x_last + 1;
        word = bits[w];
      }
      const std::size_t i = (w << 6) + static_cast<std::size_t>(__builtin_ctzll(word));
      return i > last ? x_last + 1 : x + static_cast<int>(i - first);
    }
    bool Contains(int x, int y, int z) const {
      return x >= key_lo[0] && y >= key_lo[1] && z >= key_lo[2] && x < key_lo[0] + dims[0] &&
             y < key_lo[1] + dims[1] && z < key_lo[2] + dims[2];
    }
    void SetBrick(int x, int y, int z) {
      const std::size_t n =
          BrickIndex((x - key_lo[0]) / kBrick, (y - key_lo[1]) / kBrick, (z - key_lo[2]) / kBrick);
      bricks[n >> 6] |= std::uint64_t{1} << (n & 63);
    }
    // Brick (i, j, k), counted from key_lo in bricks.
    std::size_t BrickIndex(int i, int j, int k) const {
      return (static_cast<std::size_t>(k) * static_cast<std::size_t>(brick_dims[1]) +
              static_cast<std::size_t>(j)) *
                 static_cast<std::size_t>(brick_dims[0]) +
             static_cast<std::size_t>(i);
    }
    std::size_t Index(int x, int y, int z) const {
      return (static_cast<std::size_t>(z - key_lo[2]) * static_cast<std::size_t>(dims[1]) +
              static_cast<std::size_t>(y - key_lo[1])) *
                 static_cast<std::size_t>(dims[0]) +
             static_cast<std::size_t>(x - key_lo[0]);
    }
  };
  VoxelGrid grid;
  // Every voxel beyond `grid`'s key box is an obstacle (unknown space counted as occupied); with
  // an empty grid, everything is.
  bool outside_is_obstacle = false;
  // The obstacle voxels before dilation, for measuring distances; empty when `raw_is_grid` (no
  // dilation) or when the map has no grid (then nothing is measured).
  VoxelGrid raw_grid;
  bool raw_is_grid = true;
  // m: when > 0, the checker tests the triangles against `raw_grid` at this distance exactly
  // (a triangle within it of a voxel collides) instead of against the dilated `grid`.
  double exact_margin = 0.0;
  const VoxelGrid& undilated() const { return raw_is_grid ? grid : raw_grid; }
};

}  // namespace deformd::perception
