#include "deformd/planner/library/deformation_index.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "deformd/planner/check.h"

namespace deformd::planner {

DeformationIndex::DeformationIndex(const std::vector<const Shape*>& shapes)
    : count_(shapes.size()) {
  if (count_ == 0) return;
  samples_ = shapes.front()->samples.size();
  for (std::size_t i = 0; i < count_; ++i) {
    DEFORMD_REQUIRE(shapes[i]->samples.size() == samples_,
                    "shape " + std::to_string(i) + " has " +
                        std::to_string(shapes[i]->samples.size()) +
                        " surface samples, shape 0 has " + std::to_string(samples_));
  }
  // Spread of each sample over the shapes: the extent of its bounding box.
  std::vector<double> spread(samples_, 0.0);
  for (std::size_t s = 0; s < samples_; ++s) {
    Box3 box;
    for (const Shape* shape : shapes) box.extend(shape->samples[s]);
    spread[s] = box.sizes().squaredNorm();
  }
  order_.resize(samples_);
  std::iota(order_.begin(), order_.end(), 0u);
  std::stable_sort(order_.begin(), order_.end(),
                   [&spread](std::uint32_t a, std::uint32_t b) { return spread[a] > spread[b]; });
  points_.resize(count_ * samples_ * 3);
  for (std::size_t i = 0; i < count_; ++i) {
    double* out = &points_[i * samples_ * 3];
    for (std::size_t s = 0; s < samples_; ++s) {
      const Eigen::Vector3d& p = shapes[i]->samples[order_[s]];
      out[3 * s] = p.x();
      out[3 * s + 1] = p.y();
      out[3 * s + 2] = p.z();
    }
  }
}

std::vector<std::pair<std::uint32_t, double>> DeformationIndex::Nearest(const Shape& query, int k,
                                                                        std::int64_t skip) const {
  std::vector<std::pair<std::uint32_t, double>> result;
  if (k <= 0 || count_ == 0) return result;
  DEFORMD_REQUIRE(query.samples.size() == samples_,
                  "the query shape has " + std::to_string(query.samples.size()) +
                      " surface samples, the indexed shapes have " + std::to_string(samples_));
  std::vector<double> q(samples_ * 3);
  for (std::size_t s = 0; s < samples_; ++s) {
    const Eigen::Vector3d& p = query.samples[order_[s]];
    q[3 * s] = p.x();
    q[3 * s + 1] = p.y();
    q[3 * s + 2] = p.z();
  }
  // Max-heap on (squared d_d, index): the top is the current k-th best.
  std::vector<std::pair<double, std::uint32_t>> heap;
  heap.reserve(static_cast<std::size_t>(k) + 1);
  double bound = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < count_; ++i) {
    if (static_cast<std::int64_t>(i) == skip) continue;
    const double* p = &points_[i * samples_ * 3];
    double largest = 0.0;
    bool dropped = false;
    for (std::size_t s = 0; s < 3 * samples_; s += 3) {
      const double dx = p[s] - q[s], dy = p[s + 1] - q[s + 1], dz = p[s + 2] - q[s + 2];
      largest = std::max(largest, dx * dx + dy * dy + dz * dz);
      if (largest > bound) {
        dropped = true;
        break;
      }
    }
    if (dropped) continue;
    const std::pair<double, std::uint32_t> candidate{largest, static_cast<std::uint32_t>(i)};
    if (heap.size() < static_cast<std::size_t>(k)) {
      heap.push_back(candidate);
      std::push_heap(heap.begin(), heap.end());
    } else if (candidate < heap.front()) {
      std::pop_heap(heap.begin(), heap.end());
      heap.back() = candidate;
      std::push_heap(heap.begin(), heap.end());
    } else {
      continue;
    }
    if (heap.size() == static_cast<std::size_t>(k)) bound = heap.front().first;
  }
  std::sort(heap.begin(), heap.end());
  result.reserve(heap.size());
  for (const auto& [d2, i] : heap) result.emplace_back(i, std::sqrt(d2));
  return result;
}

}  // namespace deformd::planner
