// Low-discrepancy samples of an actuator constraint m over the ranges the object file allows, so
// the library's coverage of constraint space grows evenly as samples are added (DESIGN.md §4).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner {

// A Halton sequence with random digit permutations (one permutation of {0..b-1} per dimension and
// digit, drawn from `seed`), which keeps the low discrepancy of Halton while breaking the strong
// correlation between high prime bases. Point i depends only on (dimension, seed, i).
class ScrambledHalton {
 public:
  static constexpr int kMaxDimension = 16;

  // @throws std::invalid_argument when dimension is outside [1, kMaxDimension].
  ScrambledHalton(int dimension, std::uint64_t seed);

  int dimension() const { return dimension_; }

  // The i-th point, each coordinate in [0, 1).
  Eigen::VectorXd Point(std::uint64_t index) const;

 private:
  struct Axis {
    std::uint32_t base = 2;
    std::vector<std::vector<std::uint32_t>> permutations;  // [digit][value].
  };
  int dimension_;
  std::vector<Axis> axes_;
};

// Constraint samples m_i = min + u_i (max - min) over `parameters`' ranges.
class ConstraintSequence {
 public:
  // @throws std::invalid_argument when there are no parameters or a range has max < min.
  ConstraintSequence(const std::vector<ConstraintParameter>& parameters, std::uint64_t seed);

  Eigen::VectorXd Sample(std::uint64_t index) const;

 private:
  Eigen::VectorXd min_, span_;
  ScrambledHalton halton_;
};

// A 64-bit SplitMix generator (Steele, Lea, Flood 2014): small, fast, and the same numbers on every
// platform, unlike the standard library's distributions.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();
  // Uniform in [0, bound), without modulo bias. @pre bound > 0.
  std::uint64_t Below(std::uint64_t bound);

 private:
  std::uint64_t state_;
};

}  // namespace deformd::planner
