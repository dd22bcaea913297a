#include "deformd/planner/geometry.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace deformd::planner {

void Shape::UpdateBounds() {
  bounds.setEmpty();
  for (const auto& p : vertices) bounds.extend(p);
  for (const auto& p : samples) bounds.extend(p);
}

double DeformationDistance(const Shape& a, const Shape& b) {
  assert(a.samples.size() == b.samples.size());
  double largest_sq = 0.0;
  const std::size_t n = std::min(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < n; ++i) {
    largest_sq = std::max(largest_sq, (a.samples[i] - b.samples[i]).squaredNorm());
  }
  return std::sqrt(largest_sq);
}

}  // namespace deformd::planner
