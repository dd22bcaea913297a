// The three tiers of checks as this build compiles them (a release build defines NDEBUG).
#include "deformd/planner/check.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace deformd::planner {
namespace {

TEST(CheckTest, DemandAbortsWithItsReasonTheConditionAndWhere) {
  const int voxels = 3;
  EXPECT_DEATH(DEFORMD_DEMAND(voxels == 4, "the grid lost " + std::to_string(4 - voxels)),
               "deformd: internal error: the grid lost 1 \\(voxels == 4 is false at "
               ".*check_test\\.cc:[0-9]+\\)");
}

TEST(CheckTest, DemandThatHoldsEvaluatesItsConditionOnceAndNotItsReason) {
  int evaluated = 0, reasons = 0;
  DEFORMD_DEMAND(++evaluated == 1, std::to_string(++reasons));
  EXPECT_EQ(evaluated, 1);
  EXPECT_EQ(reasons, 0);
}

TEST(CheckTest, RequireThrowsInvalidArgumentWithTheUsersMessage) {
  const double step = -0.5;
  try {
    DEFORMD_REQUIRE(step > 0.0, "max step " + std::to_string(step) + " m must be more than 0 m");
    FAIL() << "a false requirement did not throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "max step -0.500000 m must be more than 0 m");
  }
}

TEST(CheckTest, RequireThatHoldsBuildsNoMessage) {
  int messages = 0;
  EXPECT_NO_THROW(DEFORMD_REQUIRE(true, std::to_string(++messages)));
  EXPECT_EQ(messages, 0);
}

#ifdef NDEBUG
TEST(CheckTest, AssertIsNotEvaluatedInAReleaseBuild) {
  int evaluated = 0;
  DEFORMD_ASSERT(++evaluated == 0);
  EXPECT_EQ(evaluated, 0);
}
#else
TEST(CheckTest, AssertAbortsInADebugBuild) {
  EXPECT_DEATH(DEFORMD_ASSERT(1 + 1 == 3), "1 \\+ 1 == 3 is false at .*check_test\\.cc");
}
#endif

}  // namespace
}  // namespace deformd::planner
