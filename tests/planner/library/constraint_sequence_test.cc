#include "deformd/planner/library/constraint_sequence.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

namespace deformd::planner {
namespace {

TEST(ScrambledHaltonTest, SameSeedSamePointsOtherSeedOtherPoints) {
  const ScrambledHalton a(3, 7), b(3, 7), c(3, 8);
  for (std::uint64_t i = 0; i < 50; ++i) {
    EXPECT_EQ(a.Point(i), b.Point(i)) << i;
  }
  EXPECT_NE(a.Point(5), c.Point(5));
}

TEST(ScrambledHaltonTest, PointsLieInTheUnitCube) {
  const ScrambledHalton h(6, 3);
  for (std::uint64_t i = 0; i < 2000; ++i) {
    const Eigen::VectorXd u = h.Point(i);
    ASSERT_EQ(u.size(), 6);
    EXPECT_TRUE((u.array() >= 0.0).all() && (u.array() < 1.0).all()) << i;
  }
}

// The low-discrepancy property the library relies on: the first b^k points of an axis of base b
// fall one in each interval of width b^-k, whatever the scrambling.
TEST(ScrambledHaltonTest, FirstPointsStratifyEveryAxis) {
  for (std::uint64_t seed : {1u, 2u, 99u}) {
    const ScrambledHalton h(2, seed);
    std::set<int> base2, base3;
    for (std::uint64_t i = 0; i < 64; ++i) base2.insert(static_cast<int>(h.Point(i)[0] * 64));
    for (std::uint64_t i = 0; i < 27; ++i) base3.insert(static_cast<int>(h.Point(i)[1] * 27));
    EXPECT_EQ(base2.size(), 64u) << "seed " << seed;
    EXPECT_EQ(base3.size(), 27u) << "seed " << seed;
  }
}

TEST(ScrambledHaltonTest, RefusesZeroDimensions) {
  try {
    ScrambledHalton h(0, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("needs 1 to 16 dimensions, not 0"), std::string::npos)
        << e.what();
  }
}

TEST(ConstraintSequenceTest, SamplesStayInsideTheRanges) {
  const std::vector<ConstraintParameter> parameters = {{"d", "m", 0.30, 0.49},
                                                       {"theta", "rad", -1.0, 1.0}};
  const ConstraintSequence sequence(parameters, 4);
  for (std::uint64_t i = 0; i < 500; ++i) {
    const Eigen::VectorXd m = sequence.Sample(i);
    EXPECT_GE(m[0], 0.30);
    EXPECT_LT(m[0], 0.49);
    EXPECT_GE(m[1], -1.0);
    EXPECT_LT(m[1], 1.0);
  }
}

TEST(ConstraintSequenceTest, RefusesAnEmptyRangeNamingTheParameter) {
  const std::vector<ConstraintParameter> parameters = {{"xi1", "m", 0.5, 0.2}};
  try {
    ConstraintSequence sequence(parameters, 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'xi1' has an empty range"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace deformd::planner
