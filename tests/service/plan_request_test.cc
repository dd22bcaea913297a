// Plan requests are checked at the boundary: every malformed field is refused as INVALID_REQUEST
// naming the field and why, an unknown object as UNKNOWN_OBJECT, and a good request passes with
// its values in planner terms.
#include "deformd/service/plan_request.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <variant>

namespace deformd::service {
namespace {

ServiceConfig Config() {
  return ParseServiceConfig(
      "dds: {domain_id: 20, profile: ../fastdds/udp_loopback.xml}\n"
      "objects:\n"
      "  - {id: plate, object_file: ../objects/paper-steel-plate.yaml, library: /tmp/p.dlib}\n"
      "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
      "limits: {min_stream_rate_hz: 1, max_stream_rate_hz: 1000, max_deadline_s: 30}\n",
      DEFORMD_SOURCE_DIR "/deploy/config");
}

// The plate's constraint is d in [0.35, 0.5] m (deploy/objects/paper-steel-plate.yaml).
deformd::srv::Plan_Request Good() {
  deformd::srv::Plan_Request r;
  r.object_id("plate");
  r.start_constraint({0.5});
  r.start_pose().position().z(0.5);
  r.start_pose().orientation().w(1.0);
  r.goal_constraint({0.4});
  r.goal_pose().position().x(0.5);
  r.goal_pose().position().z(0.5);
  r.goal_pose().orientation().z(std::sqrt(0.5));
  r.goal_pose().orientation().w(std::sqrt(0.5));
  r.deadline_s(0.5);
  r.stream_rate_hz(500);
  r.velocity_scaling(1.0);
  r.acceleration_scaling(0.5);
  return r;
}

RequestRefusal Refused(const deformd::srv::Plan_Request& r) {
  const ServiceConfig config = Config();
  auto result = ValidatePlanRequest(r, config);
  if (auto* refusal = std::get_if<RequestRefusal>(&result)) {
    return *refusal;
  }
  return {deformd::srv::SOLVED, "", "(accepted)"};
}

TEST(PlanRequest, GoodRequestPassesInPlannerTerms) {
  const ServiceConfig config = Config();
  auto result = ValidatePlanRequest(Good(), config);
  ASSERT_TRUE(std::holds_alternative<ValidatedPlanRequest>(result))
      << std::get<RequestRefusal>(result).message;
  const auto& v = std::get<ValidatedPlanRequest>(result);
  EXPECT_EQ(v.object->id, "plate");
  EXPECT_DOUBLE_EQ(v.goal_constraint[0], 0.4);
  EXPECT_NEAR(v.X_WO_goal.rotation()(1, 0), 1.0, 1e-12);  // 90° about z.
  EXPECT_DOUBLE_EQ(v.X_WO_goal.translation().x(), 0.5);
  EXPECT_EQ(v.quality, planner::PathQuality::kBest);  // a request that names none.
}

TEST(PlanRequest, AFirstPathRequestPassesAndAnyOtherQualityIsRefusedNamingTheField) {
  auto r = Good();
  r.quality(deformd::srv::FIRST);
  const ServiceConfig config = Config();
  auto result = ValidatePlanRequest(r, config);
  ASSERT_TRUE(std::holds_alternative<ValidatedPlanRequest>(result))
      << std::get<RequestRefusal>(result).message;
  EXPECT_EQ(std::get<ValidatedPlanRequest>(result).quality, planner::PathQuality::kFirst);

  r.quality(static_cast<deformd::srv::PathQuality>(7));
  RequestRefusal f = Refused(r);
  EXPECT_EQ(f.status, deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(f.field, "quality");
  EXPECT_EQ(f.message,
            "quality: 7 is not a path quality: BEST (0) for the best path, FIRST (1) for the "
            "first valid one");
  r.quality(deformd::srv::BEST_BY_DEADLINE);
  f = Refused(r);
  EXPECT_EQ(f.field, "quality");
  EXPECT_EQ(f.message.rfind("quality: BEST_BY_DEADLINE (2) is what a reply says", 0), 0u)
      << f.message;
}

TEST(PlanRequest, NaNIsRefusedNamingTheField) {
  auto r = Good();
  r.goal_constraint({std::nan("")});
  const RequestRefusal f = Refused(r);
  EXPECT_EQ(f.status, deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(f.field, "goal_constraint[0]");
  EXPECT_EQ(f.message, "goal_constraint[0]: must be a finite number, got nan");
}

TEST(PlanRequest, WrongNumberOfConstraintValuesIsRefused) {
  auto r = Good();
  r.start_constraint({0.4, 0.1, 0.0});
  EXPECT_EQ(Refused(r).message, "start_constraint: expected 1 values (d), got 3");
}

TEST(PlanRequest, OutOfRangeConstraintIsRefusedWithTheRange) {
  auto r = Good();
  r.goal_constraint({0.9});
  EXPECT_EQ(Refused(r).message, "goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m");
}

TEST(PlanRequest, UnknownObjectIsUnknownObject) {
  auto r = Good();
  r.object_id("spoon");
  const RequestRefusal f = Refused(r);
  EXPECT_EQ(f.status, deformd::srv::UNKNOWN_OBJECT);
  EXPECT_EQ(f.message, "object_id: unknown object 'spoon'; this deformd serves: plate");
}

TEST(PlanRequest, AnEchoedObjectIdIsBounded) {
  auto r = Good();
  r.object_id(std::string(1 << 20, 'x'));
  const RequestRefusal f = Refused(r);
  EXPECT_EQ(f.status, deformd::srv::UNKNOWN_OBJECT);
  EXPECT_EQ(f.message, "object_id: unknown object '" + std::string(64, 'x') +
                           "... (1048576 bytes)'; this deformd serves: plate");
  r.object_id(std::string("a\nb\x01\xff", 5));
  EXPECT_EQ(Refused(r).message,
            "object_id: unknown object 'a?b?"
            "?'; this deformd serves: plate");
}

TEST(PlanRequest, ZeroOrHugeRateIsRefused) {
  auto r = Good();
  r.stream_rate_hz(0.0);
  EXPECT_EQ(Refused(r).message, "stream_rate_hz: must be >= 1 and <= 1000 Hz, got 0");
  r.stream_rate_hz(1e9);
  EXPECT_EQ(Refused(r).message, "stream_rate_hz: must be >= 1 and <= 1000 Hz, got 1e+09");
}

TEST(PlanRequest, ZeroDeadlineIsRefused) {
  auto r = Good();
  r.deadline_s(0.0);
  EXPECT_EQ(Refused(r).message, "deadline_s: must be > 0 and <= 30 s, got 0");
}

TEST(PlanRequest, PoseOutsideTheWorkspaceOrNotAUnitQuaternionIsRefused) {
  auto r = Good();
  r.goal_pose().position().z(-3.0);
  EXPECT_EQ(Refused(r).message,
            "goal_pose.position: (0.5, 0, -3) m is outside the workspace [-1, 1] x [-1, 1] x "
            "[0, 1.5] m");
  r = Good();
  r.start_pose().orientation().w(0.0);
  EXPECT_EQ(Refused(r).message,
            "start_pose.orientation: must be a unit quaternion (x, y, z, w), its norm is 0");
}

TEST(PlanRequest, ScalingOutsideZeroToOneIsRefused) {
  auto r = Good();
  r.velocity_scaling(0.0);
  EXPECT_EQ(Refused(r).message, "velocity_scaling: must be > 0 and <= 1, got 0");
  r = Good();
  r.acceleration_scaling(std::numeric_limits<double>::infinity());
  EXPECT_EQ(Refused(r).message, "acceleration_scaling: must be > 0 and <= 1, got inf");
}

TEST(PlanRequest, EmptyObjectIdIsInvalid) {
  auto r = Good();
  r.object_id("");
  EXPECT_EQ(Refused(r).message, "object_id: must name the object to plan for");
}

}  // namespace
}  // namespace deformd::service
