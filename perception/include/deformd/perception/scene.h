// Static obstacles (primitive boxes and triangle meshes, placed by a pose) and a rasteriser that
// turns a scene of them into an OctoMap, for scenarios and tests. Meshes are read from files by
// mesh_file.h.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/planner/geometry.h"

namespace deformd::perception {

// A solid box of edge lengths `size` (m), centred at the origin of its frame B, placed at X_WB.
struct BoxObstacle {
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  planner::Pose X_WB = planner::Pose::Identity();
};

// A triangle mesh in its frame M, placed at X_WM. Only `vertices`, `triangles` and `bounds` of the
// shape are used; the mesh is shared, so many obstacles can place one file.
struct MeshObstacle {
  std::shared_ptr<const planner::Shape> mesh;
  planner::Pose X_WM = planner::Pose::Identity();
};

struct Scene {
  std::vector<BoxObstacle> boxes;
  std::vector<MeshObstacle> meshes;
};

// Rasterises `scene` into an OctoMap OcTree (id "OcTree") of leaf size `resolution` (m): every
// leaf voxel that intersects a box or a mesh triangle is occupied, every other voxel that meets
// `known` (W; empty: none) is free, as a sensor that saw that box marks it, and nothing else is
// known. Boxes are solid; a mesh contributes the voxels its surface passes through.
// @throws std::invalid_argument when resolution is not in [1e-4, 100] m, a box size is negative
// or not finite, or a mesh is null; std::runtime_error when the scene spans more voxels than
// `max_voxels` (a guard against a mistyped resolution).
OccupancyMap RasteriseScene(const Scene& scene, double resolution,
                            const planner::Box3& known = planner::Box3(),
                            std::size_t max_voxels = std::size_t{50'000'000});

}  // namespace deformd::perception
