// A roadmap that failed requests cannot spoil: a query that solved solves again after a query
// whose start cannot connect spent its whole budget, before and after a save and load.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "roadmap_fixtures.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;
using testing::DoorwayBounds;
using testing::DoorwayOptions;
using testing::ThroughTheDoorway;

constexpr double kResolution = 0.01;

const DeformationLibrary& SmallPlateLibrary() { return testing::PaperPlateLibrary(12, 4); }

// Two halves of a low room joined by a doorway (x = 0, |y| < 0.2), and in the right half a sealed
// cell (0.41 < x, 0.21 < y) that holds the flat plate but has no way out: floor, ceiling and the
// outer walls are the workspace's bounds.
BoxWorld DoorwayWorld(std::uint64_t version = 1) {
  std::vector<Box3> boxes = testing::DoorwayWalls();
  boxes.emplace_back(Eigen::Vector3d(0.39, 0.19, 0.0), Eigen::Vector3d(0.41, 0.5, 0.4));
  boxes.emplace_back(Eigen::Vector3d(0.41, 0.19, 0.0), Eigen::Vector3d(1.0, 0.21, 0.4));
  return BoxWorld(std::move(boxes), kResolution, version);
}

// From inside the sealed cell: a free start that no motion leaves.
PlanQuery OutOfTheCell() {
  PlanQuery q = ThroughTheDoorway();
  q.start_X_WO = PoseFromXyzRpy(Eigen::Vector3d(0.45, 0.35, 0.1), Eigen::Vector3d::Zero());
  return q;
}

bool HasNodeAt(const RoadmapPlanner& planner, const Pose& X_WO) {
  for (const auto& n : planner.nodes()) {
    if (n.X_WO.isApprox(X_WO, 1e-12)) return true;
  }
  return false;
}

TEST(RoadmapBudgetTest, AQueryThatSolvedSolvesAgainAfterOneThatCannotConnect) {
  const BoxWorld world = DoorwayWorld();
  RoadmapPlanner planner(SmallPlateLibrary(), DoorwayBounds(), DoorwayOptions(), kResolution, 3);
  const PlanResult first = planner.Plan(ThroughTheDoorway(), world);
  ASSERT_TRUE(first.solved()) << first.message;

  // The cell's start grows the roadmap to its cap, then evicts to grow on, until its per-request
  // node budget runs out; its own end leaves with it.
  PlanQuery cell = OutOfTheCell();
  cell.budget.max_new_nodes = 2000;
  const PlanResult failed = planner.Plan(cell, world);
  ASSERT_EQ(failed.status, PlanStatus::kNoPath) << failed.message;
  EXPECT_EQ(failed.exhausted, BudgetLimit::kNodeBudget) << failed.message;
  EXPECT_NE(failed.message.find("node budget ran out (2000 nodes added, max_new_nodes 2000)"),
            std::string::npos)
      << failed.message;
  EXPECT_GT(failed.stats.nodes_evicted, 0u);
  EXPECT_LE(planner.num_nodes(), cell.budget.max_nodes);
  EXPECT_FALSE(HasNodeAt(planner, cell.start_X_WO));

  const PlanResult again = planner.Plan(ThroughTheDoorway(), world);
  EXPECT_TRUE(again.solved()) << again.message << " (" << planner.num_nodes() << " nodes, "
                              << planner.num_edges() << " edges)";

  const std::string path = ::testing::TempDir() + "/doorway.roadmap";
  planner.EnforceLimits(ThroughTheDoorway().budget.max_nodes, 0);
  planner.Save(path);
  auto loaded = RoadmapPlanner::Load(path, SmallPlateLibrary(), DoorwayBounds(), DoorwayOptions());
  EXPECT_LE(loaded->num_nodes(), ThroughTheDoorway().budget.max_nodes);
  const PlanResult reloaded =
      loaded->Plan(ThroughTheDoorway(), DoorwayWorld(planner.map_version()));
  EXPECT_TRUE(reloaded.solved()) << reloaded.message;
}

// Origins in two boxes, the left half and the part of the right half south of y = 0.1 (so their
// covering box is DoorwayBounds()'s): every node is in one of them, the doorway is passed, and a
// saved roadmap loads with those boxes only, not with others of the same covering box.
TEST(RoadmapBudgetTest, OriginBoxesHoldEveryNodeAndASavedRoadmapKeepsThem) {
  const BoxWorld world = DoorwayWorld();
  PlacementBounds two = DoorwayBounds();
  two.SetOriginBoxes({Box3(Eigen::Vector3d(-1.0, -0.4, 0.05), Eigen::Vector3d(0.0, 0.4, 0.15)),
                      Box3(Eigen::Vector3d(0.0, -0.4, 0.05), Eigen::Vector3d(0.5, 0.1, 0.15))});
  ASSERT_TRUE(two.origin.isApprox(DoorwayBounds().origin));
  RoadmapOptions options = DoorwayOptions();
  options.enhancement_nodes = 0;  // random walks leave the sampled placements.
  RoadmapPlanner planner(SmallPlateLibrary(), two, options, kResolution, 3);
  const PlanResult r = planner.Plan(ThroughTheDoorway(), world);
  ASSERT_TRUE(r.solved()) << r.message;
  // Enough sampled nodes that one box covering both would have put some in neither (1 in 8 of
  // its area is in neither).
  ASSERT_GT(planner.num_nodes(), 40u);
  for (const RoadmapPlanner::Node& n : planner.nodes()) {
    EXPECT_TRUE(two.ContainsOrigin(n.X_WO.translation())) << n.X_WO.translation().transpose();
  }

  const std::string path = ::testing::TempDir() + "/origin_boxes.roadmap";
  planner.Save(path);
  auto loaded = RoadmapPlanner::Load(path, SmallPlateLibrary(), two, options);
  EXPECT_EQ(loaded->num_nodes(), planner.num_nodes());
  EXPECT_EQ(loaded->bounds().origin_boxes.size(), 2u);
  PlacementBounds other = two;
  other.SetOriginBoxes({two.origin_boxes[0],
                        Box3(Eigen::Vector3d(0.0, -0.1, 0.05), Eigen::Vector3d(0.5, 0.4, 0.15))});
  ASSERT_TRUE(other.origin.isApprox(two.origin));
  try {
    RoadmapPlanner::Load(path, SmallPlateLibrary(), other, options);
    ADD_FAILURE() << "a roadmap grown in other origin boxes was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("made for other placement bounds"), std::string::npos)
        << e.what();
  }
  try {
    RoadmapPlanner::Load(path, SmallPlateLibrary(), DoorwayBounds(), options);
    ADD_FAILURE() << "a roadmap grown in two origin boxes was loaded for their covering box";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("made for other placement bounds"), std::string::npos)
        << e.what();
  }
}

TEST(RoadmapBudgetTest, NamesTheBudgetThatRanOutWithItsNumbers) {
  const BoxWorld world = DoorwayWorld();
  struct Case {
    BudgetLimit limit;
    std::string says;
    void (*set)(WorkBudget*);
  };
  const std::vector<Case> cases = {
      {BudgetLimit::kNodeBudget, "node budget ran out (100 nodes added, max_new_nodes 100)",
       [](WorkBudget* b) { b->max_new_nodes = 100; }},
      {BudgetLimit::kEdgeBudget, "edge budget ran out",
       [](WorkBudget* b) { b->max_new_edges = 50; }},
      {BudgetLimit::kCollisionChecks, "collision-check budget ran out",
       [](WorkBudget* b) { b->max_collision_checks = 300; }},
      {BudgetLimit::kDeadline, "the deadline passed",
       [](WorkBudget* b) { b->deadline = std::chrono::steady_clock::now(); }},
      // Nothing to evict: the query's own ends already fill the cap.
      {BudgetLimit::kRoadmapCap, "at its cap with nothing left to evict (",
       [](WorkBudget* b) { b->max_nodes = 2; }},
  };
  for (const Case& c : cases) {
    RoadmapPlanner planner(SmallPlateLibrary(), DoorwayBounds(), DoorwayOptions(), kResolution, 3);
    PlanQuery q = OutOfTheCell();
    c.set(&q.budget);
    const PlanResult r = planner.Plan(q, world);
    ASSERT_EQ(r.status, PlanStatus::kNoPath) << ToString(c.limit) << ": " << r.message;
    EXPECT_EQ(r.exhausted, c.limit) << ToString(c.limit) << ": " << r.message;
    EXPECT_NE(r.message.find(c.says), std::string::npos) << r.message;
    if (c.limit == BudgetLimit::kNodeBudget) {
      EXPECT_EQ(r.stats.nodes_added, 100u);
    }
    if (c.limit == BudgetLimit::kEdgeBudget) {  // a node's K connections may pass it by K - 1.
      EXPECT_LT(r.stats.edges_added, 50u + 10u);
    }
  }
}

TEST(RoadmapBudgetTest, ReportsItsMemoryAndEvictsToStayWithinIt) {
  const BoxWorld world = DoorwayWorld();
  RoadmapPlanner planner(SmallPlateLibrary(), DoorwayBounds(), DoorwayOptions(), kResolution, 3);
  const RoadmapMemory empty = planner.MemoryEstimate();
  ASSERT_TRUE(planner.Plan(ThroughTheDoorway(), world).solved());
  PlanQuery cell = OutOfTheCell();
  cell.budget.max_new_nodes = 1000;
  planner.Plan(cell, world);
  const RoadmapMemory grown = planner.MemoryEstimate();
  EXPECT_GT(grown.nodes, empty.nodes);
  EXPECT_GT(grown.edges, empty.edges);
  EXPECT_GT(grown.cells, empty.cells);
  EXPECT_GT(grown.search, empty.search);
  EXPECT_GT(grown.caches, 0u);
  EXPECT_EQ(grown.total(), grown.nodes + grown.edges + grown.cells + grown.witnesses +
                               grown.search + grown.caches);

  // A memory bound below what the roadmap holds: the next growing query evicts down to it.
  const std::size_t bound = (grown.total() + empty.total()) / 2;
  cell.budget.max_memory_bytes = bound;
  cell.budget.max_new_nodes = 200;
  const PlanResult r = planner.Plan(cell, world);
  EXPECT_GT(r.stats.nodes_evicted, 0u);
  EXPECT_LE(planner.MemoryEstimate().total(), bound);
  PlanQuery doorway = ThroughTheDoorway();
  doorway.budget.max_memory_bytes = bound;
  EXPECT_TRUE(planner.Plan(doorway, world).solved());

  // EnforceLimits: nodes, then bytes.
  planner.EnforceLimits(300, 0);
  EXPECT_LE(planner.num_nodes(), 300u);
  const std::size_t half = planner.MemoryEstimate().total() * 3 / 4;
  planner.EnforceLimits(300, half);
  EXPECT_LE(planner.MemoryEstimate().total(), half);
  EXPECT_TRUE(planner.Plan(ThroughTheDoorway(), world).solved());
}

}  // namespace
}  // namespace deformd::planner
