// Private to perception/: voxel rasterisation into an OctoMap tree, shared by the scene rasteriser
// and the snapshot builder (mesh obstacles under a clearance margin).
#pragma once

#include <octomap/OcTree.h>

#include "deformd/perception/scene.h"

namespace deformd::perception::internal {

// Marks occupied (clamping maximum, lazily: call updateInnerOccupancy after) every leaf voxel of
// `tree` that intersects the solid box; `inflate` (m) grows it on every side.
// @throws std::runtime_error when the box leaves the tree's key range or spans over max_voxels.
void RasteriseBox(const BoxObstacle& box, double inflate, std::size_t max_voxels,
                  octomap::OcTree& tree);

// Marks occupied every leaf voxel of `tree` that a triangle of the mesh passes through.
void RasteriseMesh(const MeshObstacle& mesh, std::size_t max_voxels, octomap::OcTree& tree);

// @throws std::invalid_argument (naming `what`) when the shape has no triangles, an index out of
// range or a non-finite vertex.
void CheckTriangles(const planner::Shape& shape, const std::string& what);

// World-frame bounds of a box or of a shape's bounds under a pose.
planner::Box3 TransformedBounds(const planner::Box3& box_O, const planner::Pose& X_WO);

}  // namespace deformd::perception::internal
