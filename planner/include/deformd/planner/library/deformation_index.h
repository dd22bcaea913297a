// Nearest deformations by d_d, the largest distance between corresponding surface samples (§4.3).
// d_d is an L∞ over points of an L2 per point, which no KD tree metric expresses, and the flattened
// sample vectors have hundreds of dimensions, where KD trees degrade to brute force anyway.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

// An exact brute-force index with early exit: samples are compared in order of how much they
// move across the indexed shapes, and a candidate is dropped as soon as one sample pair is
// farther apart than the current K-th best, so most candidates cost a few point comparisons.
// Immutable after construction; safe to query from several threads.
class DeformationIndex {
 public:
  // @pre every shape has the same number of samples (one model). @throws std::invalid_argument
  // when they differ.
  explicit DeformationIndex(const std::vector<const Shape*>& shapes);

  std::size_t size() const { return count_; }

  // The k indexed shapes nearest to `query` by d_d, nearest first, ties by lower index; `skip`
  // (an index, or -1) is left out. Returns (index, d_d in m) pairs.
  std::vector<std::pair<std::uint32_t, double>> Nearest(const Shape& query, int k,
                                                        std::int64_t skip = -1) const;

 private:
  std::size_t count_ = 0;
  std::size_t samples_ = 0;
  std::vector<std::uint32_t> order_;  // sample indices, most spread first.
  std::vector<double> points_;        // count_ x samples_ x 3, samples in order_.
};

}  // namespace deformd::planner
