// deformd serve --config as its own process on its own domain (ctest runs this once per profile):
// malformed requests (NaN, wrong number of constraint values, out of range, unknown object, zero
// or huge rate, deadline 0, a path quality past the enum) each get INVALID_REQUEST naming the
// field (UNKNOWN_OBJECT for the object), the service keeps answering (NO_MAP before any map),
// `deformctl plan` prints what is wrong, `deformctl publish-map` refuses a file that is not an
// OctoMap, and SIGTERM ends deformd with exit 0.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "child_process.h"
#include "deformd/service/client.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

struct Malformed {
  const char* what;
  std::function<void(deformd::srv::Plan_Request&)> spoil;
  deformd::srv::PlanStatus status;
  const char* field;
  const char* message_start;
};

TEST(DeformdPlan, MalformedRequestsNameTheFieldAndTheServiceKeepsAnswering) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kServiceMalformedUdp, kServiceMalformedShm);
  DeformdUnderTest deformd(domain, "malformed");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Malformed cases[] = {
      {"NaN", [nan](auto& r) { r.start_constraint({nan}); }, deformd::srv::INVALID_REQUEST,
       "start_constraint[0]", "start_constraint[0]: must be a finite number, got nan"},
      {"wrong count",
       [](auto& r) {
         r.goal_constraint({0.4, 0.4});
       },
       deformd::srv::INVALID_REQUEST, "goal_constraint",
       "goal_constraint: expected 1 values (d), got 2"},
      {"out of range", [](auto& r) { r.goal_constraint({0.9}); }, deformd::srv::INVALID_REQUEST,
       "goal_constraint[0]", "goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m"},
      {"unknown object", [](auto& r) { r.object_id("anvil"); }, deformd::srv::UNKNOWN_OBJECT, "",
       "object_id: unknown object 'anvil'; this deformd serves: plate"},
      {"zero rate", [](auto& r) { r.stream_rate_hz(0.0); }, deformd::srv::INVALID_REQUEST,
       "stream_rate_hz", "stream_rate_hz: must be >= 1 and <= 1000 Hz, got 0"},
      {"huge rate", [](auto& r) { r.stream_rate_hz(1e9); }, deformd::srv::INVALID_REQUEST,
       "stream_rate_hz", "stream_rate_hz: must be >= 1 and <= 1000 Hz, got 1e+09"},
      {"deadline 0", [](auto& r) { r.deadline_s(0.0); }, deformd::srv::INVALID_REQUEST,
       "deadline_s", "deadline_s: must be > 0 and <= 60 s, got 0"},
      {"quality 7", [](auto& r) { r.quality(static_cast<deformd::srv::PathQuality>(7)); },
       deformd::srv::INVALID_REQUEST, "quality",
       "quality: 7 is not a path quality: BEST (0) for the best path, FIRST (1)"},
  };
  for (const Malformed& c : cases) {
    deformd::srv::Plan_Request r = ScenarioRequest(5.0);
    c.spoil(r);
    const auto reply = client.Plan(r, kSafety);
    ASSERT_TRUE(reply.has_value()) << c.what;
    EXPECT_EQ(reply->status(), c.status) << c.what << ": " << reply->message();
    EXPECT_EQ(reply->invalid_field(), c.field) << c.what;
    EXPECT_EQ(reply->message().rfind(c.message_start, 0), 0u) << c.what << ": " << reply->message();
    EXPECT_TRUE(deformd.Running()) << c.what;
  }
  // Still answering: a valid request before any map is NO_MAP.
  const auto reply = client.Plan(ScenarioRequest(5.0), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::NO_MAP) << reply->message();

  // deformctl plan prints the refusal and exits 1.
  const std::string out = Temp("deformctl_plan_bad_" + std::to_string(domain) + ".out");
  ChildProcess plan({DEFORMCTL_BIN, "plan", "--domain", std::to_string(domain), "--object", "plate",
                     "--start", "0.5", "--start-pose=-0.25,-0.2,0.1", "--goal", "0.9",
                     "--goal-pose=-0.25,0.2,0.1", "--timeout", "30"},
                    out);
  EXPECT_EQ(plan.Wait(kSafety), std::optional<int>(1));
  EXPECT_NE(
      ReadFile(out).find("INVALID_REQUEST: goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m"),
      std::string::npos)
      << ReadFile(out);

  // publish-map refuses what is not an OctoMap, saying why, and publishes nothing.
  const std::string bad_map = Temp("not_a_map_" + std::to_string(domain) + ".bt");
  { std::ofstream(bad_map) << "# not an OctoMap\n"; }
  const struct {
    std::string file;
    std::string error;
  } bad_files[] = {
      {bad_map, "deformctl: error: " + bad_map + ": "},
      {Temp("missing.bt"), "deformctl: error: " + Temp("missing.bt") + ": cannot read"},
      {Temp("map.txt"),
       "deformctl: error: " + Temp("map.txt") + ": not an OctoMap file name (expected .bt or .ot)"},
  };
  for (const auto& bad : bad_files) {
    const std::string err = Temp("publish_map_bad_" + std::to_string(domain) + ".err");
    ChildProcess publish({DEFORMCTL_BIN, "publish-map", "--domain", std::to_string(domain),
                          bad.file, "--timeout", "5"},
                         "", err);
    EXPECT_EQ(publish.Wait(kSafety), std::optional<int>(1)) << bad.file;
    EXPECT_EQ(ReadFile(err).rfind(bad.error, 0), 0u) << ReadFile(err);
  }
  const auto after = client.Plan(ScenarioRequest(5.0), kSafety);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->status(), deformd::srv::NO_MAP) << after->message();

  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
