#include "deformd/planner/geometry.h"

#include <gtest/gtest.h>

#include <algorithm>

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

// A strip of 40 triangles along x: blocks of kBlockTriangles hold their own triangles' vertices.
TEST(Shape, BlockBoundsHoldEachRunOfTriangles) {
  Shape s;
  for (int i = 0; i <= 20; ++i) {
    s.vertices.emplace_back(0.1 * i, 0.0, 0.0);
    s.vertices.emplace_back(0.1 * i, 0.05, 0.01 * i);
  }
  for (int i = 0; i < 20; ++i) {
    s.triangles.emplace_back(2 * i, 2 * i + 2, 2 * i + 3);
    s.triangles.emplace_back(2 * i, 2 * i + 3, 2 * i + 1);
  }
  s.samples = s.vertices;
  s.UpdateBounds();
  ASSERT_TRUE(s.HasBlocks());
  const std::size_t blocks = (40 + Shape::kBlockTriangles - 1) / Shape::kBlockTriangles;
  ASSERT_EQ(s.block_bounds.size(), blocks);
  for (std::size_t k = 0; k < s.triangles.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(
          s.block_bounds[k / Shape::kBlockTriangles].contains(s.vertices[s.triangles[k][i]]))
          << "triangle " << k;
    }
  }
  // Tight: the first block reaches no further along x than its last triangle's vertices.
  const std::size_t last = Shape::kBlockTriangles - 1;
  double x_max = 0.0;
  for (int i = 0; i < 3; ++i) x_max = std::max(x_max, s.vertices[s.triangles[last][i]].x());
  EXPECT_DOUBLE_EQ(s.block_bounds[0].max().x(), x_max);
  EXPECT_TRUE(s.samples_are_vertices);
  EXPECT_TRUE(SamplesAreVertices(s));

  s.samples.front().z() += 1e-3;  // then updated again: no longer the vertices.
  s.UpdateBounds();
  EXPECT_FALSE(s.samples_are_vertices);
  EXPECT_FALSE(SamplesAreVertices(s));
}

TEST(Shape, BlocksOfAMeshWithATriangleOutOfRangeAreNone) {
  Shape s;
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  s.triangles = {{0, 1, 2}, {0, 1, 3}};
  s.UpdateBounds();
  EXPECT_TRUE(s.block_bounds.empty());
  EXPECT_FALSE(s.HasBlocks());
  Shape never_updated;
  never_updated.vertices = s.vertices;
  never_updated.triangles = {{0, 1, 2}};
  EXPECT_FALSE(never_updated.HasBlocks());
}

}  // namespace
}  // namespace deformd::planner
