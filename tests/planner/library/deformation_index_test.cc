#include "deformd/planner/library/deformation_index.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>

namespace deformd::planner {
namespace {

std::vector<Shape> RandomShapes(int count, int samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Shape> shapes(count);
  for (Shape& s : shapes) {
    for (int i = 0; i < samples; ++i) {
      // Samples move more at one end, like a plate held at the other.
      s.samples.emplace_back(i + 0.1 * i * u(rng), 0.05 * i * u(rng), 0.02 * u(rng));
    }
  }
  return shapes;
}

TEST(DeformationIndexTest, FindsTheSameNeighboursAsAFullScan) {
  const std::vector<Shape> shapes = RandomShapes(300, 40, 5);
  std::vector<const Shape*> pointers;
  for (const Shape& s : shapes) pointers.push_back(&s);
  const DeformationIndex index(pointers);
  for (std::size_t q : {0u, 17u, 299u}) {
    std::vector<std::pair<double, std::uint32_t>> all;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      if (i != q) all.emplace_back(DeformationDistance(shapes[q], shapes[i]), i);
    }
    std::sort(all.begin(), all.end());
    const auto nearest = index.Nearest(shapes[q], 12, static_cast<std::int64_t>(q));
    ASSERT_EQ(nearest.size(), 12u);
    for (std::size_t k = 0; k < nearest.size(); ++k) {
      EXPECT_EQ(nearest[k].first, all[k].second) << "query " << q << " rank " << k;
      EXPECT_DOUBLE_EQ(nearest[k].second, all[k].first);
    }
  }
}

TEST(DeformationIndexTest, BreaksTiesByTheLowerIndex) {
  Shape a, b;
  a.samples = {{0, 0, 0}, {1, 0, 0}};
  b.samples = {{0, 0, 0}, {1, 0, 1}};
  const std::vector<const Shape*> pointers = {&b, &b, &a, &b};
  const DeformationIndex index(pointers);
  const auto nearest = index.Nearest(a, 3, 2);
  ASSERT_EQ(nearest.size(), 3u);
  EXPECT_EQ(nearest[0].first, 0u);
  EXPECT_EQ(nearest[1].first, 1u);
  EXPECT_EQ(nearest[2].first, 3u);
}

TEST(DeformationIndexTest, RefusesShapesOfAnotherSampleCount) {
  Shape a, b;
  a.samples = {{0, 0, 0}};
  b.samples = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(DeformationIndex({&a, &b}), std::invalid_argument);
}

}  // namespace
}  // namespace deformd::planner
