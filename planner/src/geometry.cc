#include "deformd/planner/geometry.h"

#include <algorithm>
#include <cmath>

#include "deformd/planner/check.h"

namespace deformd::planner {

void Shape::UpdateBounds() {
  bounds.setEmpty();
  for (const auto& p : vertices) bounds.extend(p);
  for (const auto& p : samples) bounds.extend(p);
  UpdateBlocks();
}

void Shape::UpdateBlocks() {
  samples_are_vertices = false;  // compared afresh, not taken from before.
  samples_are_vertices = SamplesAreVertices(*this);
  block_bounds.assign((triangles.size() + kBlockTriangles - 1) / kBlockTriangles, Box3());
  const int n = static_cast<int>(vertices.size());
  for (const Eigen::Vector3d& v : vertices) {
    if (!v.allFinite()) {  // a broken shape: no blocks at all.
      block_bounds.clear();
      return;
    }
  }
  for (std::size_t k = 0; k < triangles.size(); ++k) {
    const Eigen::Vector3i& t = triangles[k];
    if ((t.array() < 0).any() || (t.array() >= n).any()) {  // a broken mesh: no blocks at all.
      block_bounds.clear();
      return;
    }
    Box3& box = block_bounds[k / kBlockTriangles];
    for (int i = 0; i < 3; ++i) box.extend(vertices[t[i]]);
  }
}

bool SamplesAreVertices(const Shape& shape) {
  return shape.samples_are_vertices ||
         (shape.samples.size() == shape.vertices.size() &&
          std::equal(shape.samples.begin(), shape.samples.end(), shape.vertices.begin()));
}

double DeformationDistance(const Shape& a, const Shape& b) {
  DEFORMD_ASSERT(a.samples.size() == b.samples.size());
  double largest_sq = 0.0;
  const std::size_t n = std::min(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < n; ++i) {
    largest_sq = std::max(largest_sq, (a.samples[i] - b.samples[i]).squaredNorm());
  }
  return std::sqrt(largest_sq);
}

bool TriangleMeetsCentredBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c, const Eigen::Vector3d& half) {
  const Eigen::Vector3d e0 = b - a, e1 = c - b, e2 = a - c;
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(a), p1 = axis.dot(b), p2 = axis.dot(c);
    const double r = half.dot(axis.cwiseAbs());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int j = 0; j < 3; ++j) {  // box normals
    if (std::max({a[j], b[j], c[j]}) < -half[j] || std::min({a[j], b[j], c[j]}) > half[j]) {
      return false;
    }
  }
  if (separated(e0.cross(e1))) return false;  // triangle normal
  for (const Eigen::Vector3d* e : {&e0, &e1, &e2}) {
    if (separated(Eigen::Vector3d(0, -(*e)[2], (*e)[1])) ||
        separated(Eigen::Vector3d((*e)[2], 0, -(*e)[0])) ||
        separated(Eigen::Vector3d(-(*e)[1], (*e)[0], 0))) {
      return false;
    }
  }
  return true;
}

}  // namespace deformd::planner
