#include "deformd/perception/scene.h"

#include <fcl/math/bv/OBB.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "raster.h"
#include "voxel_triangle_solver.h"

namespace deformd::perception {
namespace internal {
namespace {

constexpr int kKeyOrigin = 32768;  // OctoMap's tree_max_val: key of the voxel at coordinate 0.

// The key range [lo, hi] of leaf voxels that `box_W` touches.
void KeyRange(const octomap::OcTree& tree, const planner::Box3& box_W, std::size_t max_voxels,
              Eigen::Array3i& lo, Eigen::Array3i& hi) {
  const double res = tree.getResolution();
  double count = 1.0;
  for (int a = 0; a < 3; ++a) {
    // In double first: a key beyond int's range must be refused, not converted.
    const double lo_key = std::floor(box_W.min()[a] / res) + kKeyOrigin;
    const double hi_key = std::floor(box_W.max()[a] / res) + kKeyOrigin;
    if (!std::isfinite(lo_key) || !std::isfinite(hi_key) || lo_key < 0.0 || hi_key > 65535.0) {
      throw std::runtime_error("an obstacle extends beyond the map's range of 65536 voxels of " +
                               std::to_string(res) + " m per axis");
    }
    lo[a] = static_cast<int>(lo_key);
    hi[a] = static_cast<int>(hi_key);
    count *= hi[a] - lo[a] + 1;
  }
  if (count > static_cast<double>(max_voxels)) {
    throw std::runtime_error("an obstacle spans " + std::to_string(count) +
                             " voxels, more than the limit of " + std::to_string(max_voxels));
  }
}

fcl::OBBd VoxelObb(const octomap::OcTree& tree, int x, int y, int z) {
  const double res = tree.getResolution();
  fcl::OBBd obb;
  obb.axis.setIdentity();
  obb.To = Eigen::Vector3d((x - kKeyOrigin + 0.5) * res, (y - kKeyOrigin + 0.5) * res,
                           (z - kKeyOrigin + 0.5) * res);
  obb.extent = Eigen::Vector3d::Constant(res / 2);
  return obb;
}

void Occupy(octomap::OcTree& tree, int x, int y, int z) {
  tree.setNodeValue(
      octomap::OcTreeKey(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y),
                         static_cast<octomap::key_type>(z)),
      tree.getClampingThresMaxLog(), /*lazy_eval=*/true);
}

}  // namespace

planner::Box3 TransformedBounds(const planner::Box3& box_O, const planner::Pose& X_WO) {
  if (box_O.isEmpty()) return box_O;
  const Eigen::Vector3d center = X_WO * box_O.center();
  const Eigen::Vector3d half = X_WO.linear().cwiseAbs() * (box_O.sizes() / 2);
  return planner::Box3(center - half, center + half);
}

void RasteriseBox(const BoxObstacle& box, double inflate, std::size_t max_voxels,
                  octomap::OcTree& tree) {
  const Eigen::Vector3d half = box.size / 2 + Eigen::Vector3d::Constant(inflate);
  fcl::OBBd obb;
  obb.axis = box.X_WB.linear();
  obb.To = box.X_WB.translation();
  obb.extent = half;
  Eigen::Array3i lo, hi;
  KeyRange(tree, TransformedBounds(planner::Box3(-half, half), box.X_WB), max_voxels, lo, hi);
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      for (int x = lo[0]; x <= hi[0]; ++x) {
        if (obb.overlap(VoxelObb(tree, x, y, z))) Occupy(tree, x, y, z);
      }
    }
  }
}

void RasteriseMesh(const MeshObstacle& mesh, std::size_t max_voxels, octomap::OcTree& tree) {
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(tree.getResolution() / 2);
  for (const Eigen::Vector3i& t : mesh.mesh->triangles) {
    const Eigen::Vector3d p1 = mesh.X_WM * mesh.mesh->vertices[t[0]];
    const Eigen::Vector3d p2 = mesh.X_WM * mesh.mesh->vertices[t[1]];
    const Eigen::Vector3d p3 = mesh.X_WM * mesh.mesh->vertices[t[2]];
    planner::Box3 bounds;
    bounds.extend(p1).extend(p2).extend(p3);
    Eigen::Array3i lo, hi;
    KeyRange(tree, bounds, max_voxels, lo, hi);
    for (int z = lo[2]; z <= hi[2]; ++z) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const Eigen::Vector3d c = VoxelObb(tree, x, y, z).To;
          if (TriangleMeetsCentredBox(p1 - c, p2 - c, p3 - c, half)) {
            Occupy(tree, x, y, z);
          }
        }
      }
    }
  }
}

void CheckTriangles(const planner::Shape& shape, const std::string& what) {
  DEFORMD_REQUIRE(!shape.triangles.empty(), what + " has no triangles");
  const int n = static_cast<int>(shape.vertices.size());
  for (const Eigen::Vector3i& t : shape.triangles) {
    DEFORMD_REQUIRE((t.array() >= 0).all() && (t.array() < n).all(),
                    what + " has a triangle index out of range [0, " + std::to_string(n) + ")");
  }
  for (const Eigen::Vector3d& v : shape.vertices) {
    DEFORMD_REQUIRE(v.allFinite(), what + " has a non-finite vertex");
  }
}

}  // namespace internal

OccupancyMap RasteriseScene(const Scene& scene, double resolution, const planner::Box3& known,
                            std::size_t max_voxels) {
  DEFORMD_REQUIRE(
      resolution >= 1e-4 && resolution <= 100.0,
      "rasteriser resolution " + std::to_string(resolution) + " m out of range [0.0001, 100]");
  for (const BoxObstacle& box : scene.boxes) {
    DEFORMD_REQUIRE(box.size.allFinite() && (box.size.array() >= 0).all(),
                    "a box obstacle has a negative or non-finite size");
  }
  for (const MeshObstacle& mesh : scene.meshes) {
    DEFORMD_REQUIRE(mesh.mesh, "a mesh obstacle has no mesh");
    internal::CheckTriangles(*mesh.mesh, "a mesh obstacle");
  }
  auto tree = std::make_shared<octomap::OcTree>(resolution);
  for (const BoxObstacle& box : scene.boxes) internal::RasteriseBox(box, 0.0, max_voxels, *tree);
  for (const MeshObstacle& mesh : scene.meshes) internal::RasteriseMesh(mesh, max_voxels, *tree);
  if (!known.isEmpty()) {
    Eigen::Array3i lo, hi;
    internal::KeyRange(*tree, known, max_voxels, lo, hi);
    const float free = tree->getClampingThresMinLog();
    for (int z = lo[2]; z <= hi[2]; ++z) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const octomap::OcTreeKey key(static_cast<octomap::key_type>(x),
                                       static_cast<octomap::key_type>(y),
                                       static_cast<octomap::key_type>(z));
          if (tree->search(key) == nullptr) tree->setNodeValue(key, free, /*lazy_eval=*/true);
        }
      }
    }
  }
  tree->updateInnerOccupancy();
  tree->prune();
  return OccupancyMap(std::move(tree), "OcTree");
}

}  // namespace deformd::perception
