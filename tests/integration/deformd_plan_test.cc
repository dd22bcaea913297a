// deformd serve --config and deformctl plan as separate processes on their own domain (ctest runs
// this once per profile): a malformed request is answered INVALID_REQUEST naming the field, a
// valid one INTERNAL "planning is not available" (no planner is connected yet), the service
// survives both, and SIGTERM ends it with exit 0.
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "child_process.h"
#include "deformd/service/dds_profiles.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

using std::chrono::seconds;

constexpr seconds kSafety{60};  // Safety net only.

std::string Temp(const std::string& name) { return ::testing::TempDir() + name; }

TEST(DeformdPlan, MalformedAndValidRequestsGetOneReplyEachAndTheServiceStopsCleanly) {
  const std::uint32_t domain = DomainForProfile(kDeformdPlanUdp, kDeformdPlanShm);
  const char* profile = std::getenv(service::kProfilesEnvVar);
  ASSERT_NE(profile, nullptr);
  const std::string config = Temp("deformd_plan_test.yaml");
  {
    std::ofstream out(config);
    out << "dds: {domain_id: " << domain << ", profile: " << profile << "}\n"
        << "objects:\n"
        << "  - id: plate\n"
        << "    object_file: " << DEFORMD_SOURCE_DIR << "/deploy/objects/paper-steel-plate.yaml\n"
        << "    library: " << Temp("no-such-library.dlib") << "\n"
        << "    build_missing_library: true\n"
        << "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n"
        << "status_period_s: 0.2\n";
  }
  const std::string serve_out = Temp("deformd_plan_serve.out");
  ChildProcess deformd({DEFORMD_BIN, "serve", "--config", config}, serve_out);

  auto plan = [&](const std::string& goal, const std::string& out) {
    ChildProcess p({DEFORMCTL_BIN, "plan", "--domain", std::to_string(domain), "--object", "plate",
                    "--start", "0.5", "--start-pose", "0,0,0.5", "--goal", goal, "--goal-pose",
                    "0.3,0,0.5", "--timeout", "30"},
                   out);
    return p.Wait(kSafety);
  };
  const std::string bad_out = Temp("deformctl_plan_bad.out");
  EXPECT_EQ(plan("0.9", bad_out), std::optional<int>(1));
  EXPECT_NE(ReadFile(bad_out).find(
                "INVALID_REQUEST: goal_constraint[0] (d): 0.9 m is outside [0.35, 0.5] m"),
            std::string::npos)
      << ReadFile(bad_out);

  const std::string good_out = Temp("deformctl_plan_good.out");
  EXPECT_EQ(plan("0.4", good_out), std::optional<int>(1));
  EXPECT_NE(ReadFile(good_out).find("INTERNAL: planning is not available: no planner is "
                                    "connected to this deformd yet"),
            std::string::npos)
      << ReadFile(good_out);

  deformd.Signal(SIGTERM);
  EXPECT_EQ(deformd.Wait(kSafety), std::optional<int>(0)) << ReadFile(serve_out);
  const std::string log = ReadFile(serve_out);
  EXPECT_NE(log.find("library " + Temp("no-such-library.dlib") +
                     " missing; building libraries is not available yet"),
            std::string::npos)
      << log;
}

}  // namespace
}  // namespace deformd::testing
