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

  // Recomputes `bounds` from `vertices` and `samples`.
  void UpdateBounds();
};

// Whether the samples are the mesh's own vertices (plates sample their surface so): then one of
// the two point sets says all.
bool SamplesAreVertices(const Shape& shape);

// d_d of §4.3: the largest distance between corresponding surface samples of two deformations.
// @pre a.samples.size() == b.samples.size().
double DeformationDistance(const Shape& a, const Shape& b);

// Separating-axis test (Akenine-Moeller 2001: 3 box normals, the triangle normal, 9 edge cross
// products) of triangle (a, b, c) and the closed box [-half, half], all in the box frame.
bool TriangleMeetsCentredBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, const Eigen::Vector3d& half);

}  // namespace deformd::planner
