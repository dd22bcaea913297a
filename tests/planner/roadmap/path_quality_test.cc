// What a query may ask of its path: the first valid one (an inflated search, its length bound
// stated in the result) or the best, which past its fallback point is the best found by the
// deadline. On the U-hole of Fig. 6, budgets in collision checks so that every run repeats.
#include <gtest/gtest.h>

#include <string>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/validation/path_validator.h"
#include "roadmap_fixtures.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;
using testing::UHoleBounds;

constexpr double kResolution = 0.01;
constexpr std::uint64_t kSeed = 7;

const DeformationLibrary& PlateLibrary() { return testing::PaperPlateLibrary(40, 8); }
BoxWorld UHoleWorld() { return testing::UHoleWorld(PlateLibrary().model(), kResolution); }

RoadmapOptions UHoleOptions() { return testing::UHoleOptions(); }

PlanResult PlanUHole(PathQuality quality, std::size_t max_collision_checks) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, kSeed);
  PlanQuery query = testing::UHoleQuery(max_collision_checks);
  query.quality = quality;
  return planner.Plan(query, world);
}

void ExpectValid(const PlanResult& r) {
  const BoxWorld world = UHoleWorld();
  const ValidationReport report =
      ValidatePath(r.path, PlateLibrary().model(), world, UHoleBounds().workspace);
  EXPECT_TRUE(report.valid) << report.reason;
  EXPECT_TRUE(r.path.front().X_WO.isApprox(testing::UHoleQuery(0).start_X_WO));
  EXPECT_TRUE(r.path.back().X_WO.isApprox(testing::UHoleQuery(0).goal_X_WO));
}

// The best within an ample budget, shared by the tests that compare with it.
const PlanResult& Best() {
  static const PlanResult* best = new PlanResult(PlanUHole(PathQuality::kBest, 300000));
  return *best;
}

TEST(PathQualityTest, TheBestWithinItsBudgetIsProvenTheBest) {
  const PlanResult& r = Best();
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_EQ(r.returned, ReturnedPath::kBest);
  EXPECT_EQ(r.length_bound, 1.0);
  ExpectValid(r);
}

TEST(PathQualityTest, AFirstQuerySolvesTheUHoleWithAValidPathAndItsBound) {
  const PlanResult r = PlanUHole(PathQuality::kFirst, 300000);
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_EQ(r.returned, ReturnedPath::kFirst);
  EXPECT_EQ(r.length_bound, kFirstLengthWeight);
  EXPECT_GT(r.stats.distinct_deformations, 1);  // it bent the plate through the hole.
  ExpectValid(r);
}

TEST(PathQualityTest, ABestQueryPastHalfItsChecksReturnsTheBestFoundByTheDeadline) {
  ASSERT_TRUE(Best().solved()) << Best().message;
  // The checks the best took, as the whole budget: half of it comes before the best is proven.
  const PlanResult r = PlanUHole(PathQuality::kBest, Best().stats.collision_checks);
  ASSERT_TRUE(r.solved()) << r.message;
  EXPECT_EQ(r.returned, ReturnedPath::kBestByDeadline);
  EXPECT_EQ(r.length_bound, kFirstLengthWeight);
  EXPECT_GE(r.stats.collision_checks, Best().stats.collision_checks / 2);  // past the point.
  ExpectValid(r);
}

TEST(PathQualityTest, ABestQueryFailsAsBeforeWhenNotEvenAFirstPathIsFound) {
  const PlanResult r = PlanUHole(PathQuality::kBest, 200);
  EXPECT_EQ(r.status, PlanStatus::kNoPath);
  EXPECT_EQ(r.exhausted, BudgetLimit::kCollisionChecks) << r.message;
  EXPECT_NE(r.message.find("no path:"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace deformd::planner
