// DEFORMD_ASSERT as a debug build compiles it, whatever this build's type.
#undef NDEBUG
#include <gtest/gtest.h>

#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

TEST(CheckDebugTest, AssertAbortsWithTheConditionAndWhere) {
  EXPECT_DEATH(DEFORMD_ASSERT(1 + 1 == 3),
               "deformd: internal error: an assumption of the code failed \\(1 \\+ 1 == 3 is "
               "false at .*check_debug_test\\.cc:[0-9]+\\)");
}

TEST(CheckDebugTest, AssertThatHoldsEvaluatesItsConditionOnce) {
  int evaluated = 0;
  DEFORMD_ASSERT(++evaluated == 1);
  EXPECT_EQ(evaluated, 1);
}

}  // namespace
}  // namespace deformd::planner
