// The property map-change repair keeps (roadmap_repair.cc): a node or edge whose state is the one
// a check from nothing gives it in the old map, and that ApplyChange (with or without the new
// map's checker) leaves settled, has the state a check from nothing gives it in the new map.
// Boxes come and go in the box world of the U-hole, for several roadmap seeds. (An enhancement
// walk's edge is settled by the walk's own steps, which a check from nothing may not repeat: the
// property is of repair, so it starts from what agreed before the change.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "roadmap_fixtures.h"
#include "u_hole_world.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;
using testing::UHoleBounds;

using State = RoadmapPlanner::CheckState;

constexpr double kResolution = 0.01;

const DeformationLibrary& PlateLibrary() { return testing::PaperPlateLibrary(40, 8); }
BoxWorld UHoleWorld() { return testing::UHoleWorld(PlateLibrary().model(), kResolution); }
PlanQuery UHoleQuery() { return testing::UHoleQuery(20000); }

RoadmapOptions UHoleOptions() { return testing::UHoleOptions(20, 10); }

// A box of 1 to 6 cm a side somewhere in the room the plate moves in.
Box3 RandomBox(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> x(-0.32, 0.0), y(-0.3, 0.3), z(0.0, 0.18),
      half(0.005, 0.03);
  const Eigen::Vector3d c(x(rng), y(rng), z(rng));
  const Eigen::Vector3d h = Eigen::Vector3d::Constant(half(rng));
  return Box3(c - h, c + h);
}

// A box of 1 to 4 cm a side around a surface point of a node the last found path went through,
// so that the change overturns checked items (and its removal frees what it blocked); a random
// box when no path was found.
Box3 BoxOnTheLastPath(const RoadmapPlanner& planner, std::mt19937_64& rng) {
  std::uint32_t last = 0;
  for (const auto& n : planner.nodes()) last = std::max(last, n.served);
  std::vector<std::uint32_t> on_path;
  for (std::uint32_t n = 0; n < planner.num_nodes(); ++n) {
    if (last > 0 && planner.nodes()[n].served == last) on_path.push_back(n);
  }
  if (on_path.empty()) return RandomBox(rng);
  const auto& node =
      planner
          .nodes()[on_path[std::uniform_int_distribution<std::size_t>(0, on_path.size() - 1)(rng)]];
  const Shape& shape = planner.deformations().at(node.deformation).shape;
  const Eigen::Vector3d p =
      node.X_WO *
      shape.samples[std::uniform_int_distribution<std::size_t>(0, shape.samples.size() - 1)(rng)];
  const Eigen::Vector3d h =
      Eigen::Vector3d::Constant(std::uniform_real_distribution<double>(0.005, 0.02)(rng));
  return Box3(p - h, p + h);
}

// What a check from nothing in `now` says of the items: by ItemId::Dense, whether the item is
// settled (free or blocked) and its state is the one that check gives.
std::vector<char> ExactItems(RoadmapPlanner& planner, const CollisionChecker& now) {
  std::vector<char> exact(2 * std::max(planner.num_nodes(), planner.num_edges()), 0);
  for (std::uint32_t n = 0; n < planner.num_nodes(); ++n) {
    const State s = planner.nodes()[n].state;
    exact[ItemId::Node(n).Dense()] =
        s != State::kUnchecked && planner.CheckFromScratch(false, n, now) == s;
  }
  for (std::uint32_t e = 0; e < planner.num_edges(); ++e) {
    const State s = planner.edges()[e].state;
    exact[ItemId::Edge(e).Dense()] =
        s != State::kUnchecked && planner.CheckFromScratch(true, e, now) == s;
  }
  return exact;
}

State StateOf(const RoadmapPlanner& planner, ItemId item) {
  return item.is_node() ? planner.nodes()[item.index].state : planner.edges()[item.index].state;
}

std::string Describe(const RoadmapPlanner& planner, ItemId item) {
  return std::string(item.is_node() ? "node " : "edge ") + std::to_string(item.index) +
         (StateOf(planner, item) == State::kFree ? " kept free" : " kept blocked");
}

enum class Repair { kReopenOnly, kWithNewChecker, kUnsidedRegion };

const char* Name(Repair r) {
  switch (r) {
    case Repair::kReopenOnly:
      return "ApplyChange(region)";
    case Repair::kWithNewChecker:
      return "ApplyChange(region, now)";
    case Repair::kUnsidedRegion:
      return "ApplyChange(unsided region)";
  }
  return "?";
}

// For each seed: a solved roadmap, then boxes added and removed (the U-hole's own walls among
// them), each change repaired one way and followed by a query that settles items again.
void ExpectSettledItemsMatchFreshChecks(Repair repair) {
  for (std::uint64_t seed : {3u, 11u, 29u}) {
    SCOPED_TRACE("seed " + std::to_string(seed) + ", " + Name(repair));
    std::mt19937_64 rng(seed);
    BoxWorld world = UHoleWorld();
    const std::size_t walls = world.boxes().size();
    RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, seed);
    planner.Plan(UHoleQuery(), world);
    std::size_t kept = 0, reopened = 0;
    for (int change = 0; change < 9; ++change) {
      SCOPED_TRACE("change " + std::to_string(change));
      const std::vector<char> exact = ExactItems(planner, world);
      ChangedRegion region;
      BoxWorld next = world;
      std::uniform_int_distribution<std::size_t> wall(0, walls - 1);
      switch (change % 3) {  // a box onto the last path, its removal, then another change.
        case 0:
          next = world.With(BoxOnTheLastPath(planner, rng), &region);
          break;
        case 1:
          next = world.Without(world.boxes().size() - 1, &region);
          break;
        default:
          next = change % 2 == 0 ? world.With(RandomBox(rng), &region)
                                 : world.Without(wall(rng), &region);
          break;
      }
      if (repair == Repair::kUnsidedRegion) region.sided = false;
      if (repair == Repair::kWithNewChecker) {
        planner.ApplyChange(region, next);
      } else {
        planner.ApplyChange(region);
      }
      world = std::move(next);
      ASSERT_EQ(planner.map_version(), world.version());
      const std::vector<char> now = ExactItems(planner, world);
      for (std::uint32_t dense = 0; dense < exact.size(); ++dense) {
        if (!exact[dense]) continue;
        const ItemId item = ItemId::FromDense(dense);
        if (item.index >= (item.is_node() ? planner.num_nodes() : planner.num_edges())) continue;
        if (StateOf(planner, item) == State::kUnchecked) {
          ++reopened;
          continue;
        }
        ++kept;
        EXPECT_TRUE(now[dense]) << Describe(planner, item);
      }
      planner.Plan(UHoleQuery(), world);  // settles re-opened items again.
    }
    // Neither re-opening everything nor keeping nothing settled meets the property trivially.
    EXPECT_GT(kept, 0u);
    EXPECT_GT(reopened, 0u);
  }
}

TEST(RoadmapRepairTest, ExactItemsApplyChangeLeavesSettledStayExactInTheNewMap) {
  ExpectSettledItemsMatchFreshChecks(Repair::kReopenOnly);
}

TEST(RoadmapRepairTest, ExactItemsApplyChangeWithTheNewCheckerLeavesSettledStayExact) {
  ExpectSettledItemsMatchFreshChecks(Repair::kWithNewChecker);
}

TEST(RoadmapRepairTest, ExactItemsAnUnsidedChangeLeavesSettledStayExactInTheNewMap) {
  ExpectSettledItemsMatchFreshChecks(Repair::kUnsidedRegion);
}

}  // namespace
}  // namespace deformd::planner
