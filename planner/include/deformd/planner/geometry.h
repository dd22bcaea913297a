// Geometric value types shared by every part of the planner: poses, boxes and the shape of one
// deformation in the object frame O. SI units (m, rad) throughout.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace deformd::planner {

using Pose = Eigen::Isometry3d;  // X_AB: pose of frame B measured in frame A.
using Box3 = Eigen::AlignedBox3d;

// The shape of one deformation, expressed in the object frame O.
// Every deformation of one model has the same number of `samples`, in the same order, so the
// deformation distance d_d (paper §4.3) compares corresponding points.
struct Shape {
  std::vector<Eigen::Vector3d> samples;    // p_OS: surface samples.
  std::vector<Eigen::Vector3d> vertices;   // p_OV: triangle mesh vertices.
  std::vector<Eigen::Vector3i> triangles;  // indices into `vertices`, counter-clockwise outward.
  Box3 bounds;                             // bounding box of `vertices` and `samples` in O.
  // Derived from the rest, as `bounds` is, by UpdateBounds() or UpdateBlocks(): the bounds in O of
  // the vertices of each run of kBlockTriangles consecutive triangles (the last run may be
  // shorter), so that a test against a small region skips whole runs; and whether the samples are
  // the vertices (SamplesAreVertices), so that hot paths need not compare them. A shape whose
  // points or triangles change must be updated again.
  static constexpr std::size_t kBlockTriangles = 16;
  std::vector<Box3> block_bounds;
  bool samples_are_vertices = false;

  // Recomputes `bounds` from `vertices` and `samples`, then UpdateBlocks().
  void UpdateBounds();
  // Recomputes `block_bounds` and `samples_are_vertices` (not `bounds`); a triangle index beyond
  // `vertices` or a vertex that is not finite leaves no blocks.
  void UpdateBlocks();
  // Whether `block_bounds` has one box per run of `triangles` (false for a shape never updated,
  // with a triangle index out of range or a vertex not finite, unless it has no triangles).
  bool HasBlocks() const {
    return block_bounds.size() == (triangles.size() + kBlockTriangles - 1) / kBlockTriangles;
  }
};

// Whether the samples are the mesh's own vertices (plates sample their surface so): then one of
// the two point sets says all. Compares them unless the shape's samples_are_vertices says so.
bool SamplesAreVertices(const Shape& shape);

// d_d of §4.3: the largest distance between corresponding surface samples of two deformations.
// @pre a.samples.size() == b.samples.size().
double DeformationDistance(const Shape& a, const Shape& b);

// Separating-axis test (Akenine-Moeller 2001: 3 box normals, the triangle normal, 9 edge cross
// products) of triangle (a, b, c) and the closed box [-half, half], all in the box frame.
bool TriangleMeetsCentredBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, const Eigen::Vector3d& half);

}  // namespace deformd::planner
