#include "deformd/planner/library/constraint_sequence.h"

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

constexpr std::uint32_t kPrimes[ScrambledHalton::kMaxDimension] = {2,  3,  5,  7,  11, 13, 17, 19,
                                                                   23, 29, 31, 37, 41, 43, 47, 53};

// Digits per axis: enough that b^digits >= 2^40, beyond any sample count and below double epsilon
// where it matters.
int DigitsFor(std::uint32_t base) {
  int digits = 0;
  double reach = 1.0;
  while (reach < 1099511627776.0) {
    reach *= base;
    ++digits;
  }
  return digits;
}

}  // namespace

std::uint64_t SplitMix64::Next() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t SplitMix64::Below(std::uint64_t bound) {
  const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % bound);
  std::uint64_t r = Next();
  while (r >= limit) r = Next();
  return r % bound;
}

ScrambledHalton::ScrambledHalton(int dimension, std::uint64_t seed) : dimension_(dimension) {
  DEFORMD_REQUIRE(dimension >= 1 && dimension <= kMaxDimension,
                  "a Halton sequence needs 1 to " + std::to_string(kMaxDimension) +
                      " dimensions, not " + std::to_string(dimension));
  SplitMix64 rng(seed ^ 0x5deece66dULL);
  axes_.resize(dimension);
  for (int d = 0; d < dimension; ++d) {
    Axis& axis = axes_[d];
    axis.base = kPrimes[d];
    axis.permutations.resize(DigitsFor(axis.base));
    for (auto& perm : axis.permutations) {
      perm.resize(axis.base);
      std::iota(perm.begin(), perm.end(), 0u);
      for (std::uint32_t k = axis.base - 1; k > 0; --k) {  // Fisher-Yates.
        std::swap(perm[k], perm[rng.Below(k + 1)]);
      }
    }
  }
}

Eigen::VectorXd ScrambledHalton::Point(std::uint64_t index) const {
  Eigen::VectorXd u(dimension_);
  for (int d = 0; d < dimension_; ++d) {
    const Axis& axis = axes_[d];
    const double inv_base = 1.0 / axis.base;
    double scale = inv_base, value = 0.0;
    std::uint64_t rest = index;
    for (const auto& perm : axis.permutations) {
      value += perm[rest % axis.base] * scale;
      rest /= axis.base;
      scale *= inv_base;
    }
    u[d] = value < 1.0 ? value : std::nextafter(1.0, 0.0);
  }
  return u;
}

ConstraintSequence::ConstraintSequence(const std::vector<ConstraintParameter>& parameters,
                                       std::uint64_t seed)
    : halton_(parameters.empty() ? 1 : static_cast<int>(parameters.size()), seed) {
  DEFORMD_REQUIRE(!parameters.empty(), "the model has no constraint parameters");
  const int n = static_cast<int>(parameters.size());
  min_.resize(n);
  span_.resize(n);
  for (int i = 0; i < n; ++i) {
    const ConstraintParameter& p = parameters[i];
    DEFORMD_REQUIRE(p.max >= p.min, "constraint parameter '" + p.name + "' has an empty range [" +
                                        std::to_string(p.min) + ", " + std::to_string(p.max) + "]");
    min_[i] = p.min;
    span_[i] = p.max - p.min;
  }
}

Eigen::VectorXd ConstraintSequence::Sample(std::uint64_t index) const {
  return min_ + halton_.Point(index).cwiseProduct(span_);
}

}  // namespace deformd::planner
