#include "deformd/planner/geometry.h"

#include <gtest/gtest.h>

namespace deformd::planner {
namespace {

TEST(DeformationDistance, IsTheLargestDistanceBetweenCorrespondingSamples) {
  Shape a, b;
  a.samples = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  b.samples = {{0, 0, 0.1}, {1, 0, 0.3}, {2, 0.2, 0}};
  EXPECT_DOUBLE_EQ(DeformationDistance(a, b), 0.3);
  EXPECT_DOUBLE_EQ(DeformationDistance(a, a), 0.0);
}

TEST(Shape, BoundsCoverVerticesAndSamples) {
  Shape s;
  s.vertices = {{-1, 0, 0}, {1, 2, 0}};
  s.samples = {{0, 0, 3}};
  s.UpdateBounds();
  EXPECT_EQ(s.bounds.min(), Eigen::Vector3d(-1, 0, 0));
  EXPECT_EQ(s.bounds.max(), Eigen::Vector3d(1, 2, 3));
}

}  // namespace
}  // namespace deformd::planner
