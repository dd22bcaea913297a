#include "deformd/planner/roadmap/placement.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "deformd/planner/roadmap/cell_index.h"
#include "deformd/planner/roadmap/item_id.h"
#include "deformd/planner/roadmap/roadmap_planner.h"

namespace deformd::planner {
namespace {

// Origins in a corridor (volume 1 m^3) and a room (3 m^3) that do not touch: every draw is in one
// of them, the room's share of the draws is its share of the volume, and a point of the covering
// box in neither is not an origin.
TEST(PlacementTest, OriginBoxesAreDrawnByVolumeAndAPointInNoneIsOutside) {
  PlacementBounds b;
  const Box3 corridor(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(4, 0.5, 0.5));
  const Box3 room(Eigen::Vector3d(1, -3, 0), Eigen::Vector3d(3, -1.5, 1));
  b.SetOriginBoxes({corridor, room});
  EXPECT_TRUE(b.origin.isApprox(Box3(Eigen::Vector3d(0, -3, 0), Eigen::Vector3d(4, 0.5, 1))));
  ASSERT_EQ(b.OriginBoxes().size(), 2u);
  EXPECT_TRUE(b.ContainsOrigin(Eigen::Vector3d(0.5, 0.25, 0.25)));  // the corridor
  EXPECT_TRUE(b.ContainsOrigin(Eigen::Vector3d(2, -2, 0.75)));      // the room
  EXPECT_FALSE(b.ContainsOrigin(Eigen::Vector3d(0.5, -2, 0.25)));   // covered, in neither
  EXPECT_FALSE(b.ContainsOrigin(Eigen::Vector3d(2, 0.25, 0.75)));   // above the corridor
  EXPECT_TRUE(b.origin.contains(Eigen::Vector3d(0.5, -2, 0.25)));

  std::mt19937_64 rng(7);
  const int n = 40000;
  int in_room = 0;
  Box3 seen_corridor, seen_room;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = b.SampleOrigin(rng);
    ASSERT_TRUE(b.ContainsOrigin(p)) << p.transpose();
    if (room.contains(p)) {
      ++in_room;
      seen_room.extend(p);
    } else {
      seen_corridor.extend(p);
    }
  }
  // Binomial(40000, 0.75): standard deviation 0.0022 of the share.
  EXPECT_NEAR(static_cast<double>(in_room) / n, 0.75, 0.01);
  // Each box is drawn over the whole of it.
  EXPECT_GT(seen_corridor.volume(), 0.95 * corridor.volume());
  EXPECT_GT(seen_room.volume(), 0.95 * room.volume());
}

// One box, given as `origin` or as a list of one: the same draws as min + u (max - min) per axis.
TEST(PlacementTest, OneOriginBoxDrawsAsTheSingleBoxAlwaysDid) {
  const Box3 box(Eigen::Vector3d(-1, 0, 2), Eigen::Vector3d(1, 0.5, 2));  // flat in z
  PlacementBounds single;
  single.origin = box;
  PlacementBounds listed;
  listed.SetOriginBoxes({box});
  EXPECT_TRUE(listed.origin.isApprox(box));
  std::mt19937_64 a(3), b(3), c(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector3d expected;
    for (int k = 0; k < 3; ++k)
      expected[k] = box.min()[k] + unit(c) * (box.max()[k] - box.min()[k]);
    EXPECT_EQ(single.SampleOrigin(a), expected);
    EXPECT_EQ(listed.SampleOrigin(b), expected);
  }
  EXPECT_TRUE(single.ContainsOrigin(Eigen::Vector3d(0, 0.25, 2)));
  EXPECT_FALSE(single.ContainsOrigin(Eigen::Vector3d(0, 0.25, 2.01)));
}

// Boxes of no volume (two points): each drawn alike.
TEST(PlacementTest, OriginBoxesOfNoVolumeAreDrawnAlike) {
  PlacementBounds b;
  const Eigen::Vector3d p(1, 2, 3), q(-1, 0, 0.5);
  b.SetOriginBoxes({Box3(p, p), Box3(q, q)});
  std::mt19937_64 rng(11);
  int at_p = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o = b.SampleOrigin(rng);
    ASSERT_TRUE(o == p || o == q) << o.transpose();
    at_p += o == p;
  }
  EXPECT_NEAR(at_p / 2000.0, 0.5, 0.05);
}

TEST(PlacementTest, RigidMotionBoundHoldsForEveryPointAndStep) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Pose a = PoseFromXyzRpy({u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)});
    const Pose b = PoseFromXyzRpy({u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)});
    const double radius = 0.5;
    const Eigen::Vector3d p = radius * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const int n = 50;
    const double bound = RigidMotionBound(a, b, radius) / n;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p0 = InterpolatePlacement(a, b, double(i) / n) * p;
      const Eigen::Vector3d p1 = InterpolatePlacement(a, b, double(i + 1) / n) * p;
      ASSERT_LE((p1 - p0).norm(), bound + 1e-12);
    }
    EXPECT_TRUE(InterpolatePlacement(a, b, 0.0).isApprox(a));
    EXPECT_TRUE(InterpolatePlacement(a, b, 1.0).isApprox(b));
  }
}

// The cell index and roadmap files key items by one integer: node n is 2n, edge e is 2e + 1,
// and each integer names exactly one item again.
TEST(ItemIdTest, DenseInterleavesNodesAndEdgesAndNamesTheSameItemBack) {
  EXPECT_EQ(ItemId::Node(0).Dense(), 0u);
  EXPECT_EQ(ItemId::Edge(0).Dense(), 1u);
  EXPECT_EQ(ItemId::Node(7).Dense(), 14u);
  EXPECT_EQ(ItemId::Edge(7).Dense(), 15u);
  for (std::uint32_t dense = 0; dense < 64; ++dense) {
    const ItemId item = ItemId::FromDense(dense);
    EXPECT_EQ(item.Dense(), dense);
    EXPECT_EQ(item.is_edge(), dense % 2 == 1);
    EXPECT_EQ(item.index, dense / 2);
  }
  EXPECT_NE(ItemId::Node(3), ItemId::Edge(3));
  EXPECT_EQ(ItemId::FromDense(ItemId::Edge(1u << 30).Dense()), ItemId::Edge(1u << 30));
}

TEST(CellIndexTest, ItemsTouchingReturnsExactlyTheItemsWithAnOverlappingCell) {
  CellIndex index(0.1);
  std::vector<CellKey> a, b;
  index.CellsOfBox(Box3(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.05, 0.05, 0.05)), &a);
  index.CellsOfBox(Box3(Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.75, 0.55, 0.55)), &b);
  index.Set(0, a);
  index.Set(3, b);
  EXPECT_EQ(index.ItemsTouching(
                {Box3(Eigen::Vector3d(0.02, 0.02, 0.02), Eigen::Vector3d(0.03, 0.03, 0.03))}),
            std::vector<std::uint32_t>{0});
  EXPECT_EQ(index.ItemsTouching(
                {Box3(Eigen::Vector3d(0.7, 0.52, 0.52), Eigen::Vector3d(0.71, 0.53, 0.53))}),
            std::vector<std::uint32_t>{3});
  EXPECT_TRUE(
      index.ItemsTouching({Box3(Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Vector3d(0.35, 0.35, 0.35))})
          .empty());
  index.Clear(3);
  EXPECT_TRUE(index
                  .ItemsTouching(
                      {Box3(Eigen::Vector3d(0.7, 0.52, 0.52), Eigen::Vector3d(0.71, 0.53, 0.53))})
                  .empty());
  EXPECT_THROW(CellIndex(0.0), std::invalid_argument);
}

// The 655 m cube of a map whose root has 8 occupied children spans 4e12 cells of 0.04 m: the
// answer comes from the index's own few cells, and boxes partly inside the index's extent are
// clipped to it.
TEST(CellIndexTest, ItemsTouchingAHugeBoxCostsWhatTheIndexHolds) {
  CellIndex index(0.04);
  std::vector<CellKey> a, b;
  index.CellsOfBox(Box3(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.1, 0.1, 0.1)), &a);
  index.CellsOfBox(Box3(Eigen::Vector3d(1.0, 1.0, 1.0), Eigen::Vector3d(1.05, 1.05, 1.05)), &b);
  index.Set(0, a);
  index.Set(1, b);
  const double half = 0.01 * (1 << 15);
  const Box3 cube(Eigen::Vector3d::Constant(-half), Eigen::Vector3d::Constant(half));
  EXPECT_EQ(index.ItemsTouching({cube}), (std::vector<std::uint32_t>{0, 1}));
  // Beyond the key range, and reaching into the index from far away.
  EXPECT_EQ(
      index.ItemsTouching({Box3(Eigen::Vector3d::Constant(-1e9), Eigen::Vector3d::Constant(0.05))}),
      std::vector<std::uint32_t>{0});
  EXPECT_EQ(index.ItemsTouching(
                {Box3(Eigen::Vector3d::Constant(1.02), Eigen::Vector3d::Constant(1e300))}),
            std::vector<std::uint32_t>{1});
  EXPECT_TRUE(
      index.ItemsTouching({Box3(Eigen::Vector3d::Constant(0.5), Eigen::Vector3d::Constant(0.6))})
          .empty());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(
      index.ItemsTouching({Box3(Eigen::Vector3d::Constant(nan), Eigen::Vector3d::Constant(1.0))})
          .empty());
}

// Many small boxes that overlap (a change dilated voxel by voxel), with and without one large box:
// the items are those whose recorded cells meet the boxes' cells, and those each box alone finds,
// each once, in order.
TEST(CellIndexTest, ItemsTouchingManyOverlappingBoxesIsTheUnionOfEachBoxAlone) {
  CellIndex index(0.04);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> at(0.0, 1.0), size(0.01, 0.12);
  for (std::uint32_t item = 0; item < 200; ++item) {
    std::vector<CellKey> cells;
    const Eigen::Vector3d lo(at(rng), at(rng), at(rng));
    index.CellsOfBox(Box3(lo, lo + Eigen::Vector3d::Constant(size(rng))), &cells);
    index.Set(item, cells);
  }
  std::vector<Box3> boxes;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d c =
        Eigen::Vector3d(0.4, 0.4, 0.4) + 0.2 * Eigen::Vector3d(at(rng), at(rng), at(rng));
    boxes.emplace_back(c - Eigen::Vector3d::Constant(0.03), c + Eigen::Vector3d::Constant(0.03));
  }
  auto union_of_each = [&index](const std::vector<Box3>& bs) {
    std::vector<std::uint32_t> all;
    for (const Box3& b : bs) {
      for (std::uint32_t item : index.ItemsTouching({b})) all.push_back(item);
    }
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    return all;
  };
  // The reference by the cells themselves: an item whose recorded cells meet a box's cells.
  std::vector<CellKey> box_cells;
  for (const Box3& b : boxes) index.CellsOfBox(b, &box_cells);
  std::sort(box_cells.begin(), box_cells.end());
  std::vector<std::uint32_t> expected;
  for (std::uint32_t item = 0; item < 200; ++item) {
    for (CellKey c : index.cells_of(item)) {
      if (std::binary_search(box_cells.begin(), box_cells.end(), c)) {
        expected.push_back(item);
        break;
      }
    }
  }
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(index.ItemsTouching(boxes), expected);
  EXPECT_EQ(union_of_each(boxes), expected);
  boxes.emplace_back(Eigen::Vector3d::Constant(-50.0), Eigen::Vector3d(0.2, 0.2, 50.0));
  EXPECT_EQ(index.ItemsTouching(boxes), union_of_each(boxes));
}

TEST(CellCollectorTest, GathersEachCellOnceInsideAndOutsideItsGrid) {
  CellIndex index(0.1);
  CellCollector collector(index,
                          Box3(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, 1.0, 1.0)));
  // Overlapping boxes, one of them reaching past the grid (its cells are kept too).
  const std::vector<Box3> boxes = {
      Box3(Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Vector3d(0.25, 0.15, 0.15)),
      Box3(Eigen::Vector3d(0.15, 0.05, 0.05), Eigen::Vector3d(0.35, 0.15, 0.15)),
      Box3(Eigen::Vector3d(0.95, 0.95, 0.95), Eigen::Vector3d(1.45, 0.95, 0.95))};
  std::vector<CellKey> expected;
  for (const Box3& b : boxes) {
    collector.Add(b);
    index.CellsOfBox(b, &expected);
  }
  std::sort(expected.begin(), expected.end());
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
  std::vector<CellKey> got = collector.Take();
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, expected);
  // A fresh start after Take: the same box again gives its cells again.
  collector.Add(boxes[0]);
  std::vector<CellKey> again;
  index.CellsOfBox(boxes[0], &again);
  std::vector<CellKey> second = collector.Take();
  std::sort(second.begin(), second.end());
  std::sort(again.begin(), again.end());
  EXPECT_EQ(second, again);
  EXPECT_TRUE(collector.empty());
}

}  // namespace
}  // namespace deformd::planner
