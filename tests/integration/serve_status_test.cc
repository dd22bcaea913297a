// deformd and deformctl as separate processes on their own domain (ctest runs this once per
// profile): `deformctl status` prints a heartbeat of a running `deformd serve`, SIGINT and SIGTERM
// end deformd with exit 0, and status without a deformd fails with a message and exit 1.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "child_process.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

using std::chrono::seconds;

constexpr seconds kSafety{60};  // Safety net only.

std::uint32_t Domain() { return DomainForProfile(kServeStatusUdp, kServeStatusShm); }

// Per domain: the runs under the two profiles go side by side and must not share files.
std::string Temp(const std::string& name) {
  return ::testing::TempDir() + std::to_string(Domain()) + "_" + name;
}

// Starts deformd, reads one heartbeat with deformctl, then stops deformd with `signal`.
void ServeReportAndStop(int signal) {
  const std::string domain = std::to_string(Domain());
  ChildProcess deformd({DEFORMD_BIN, "serve", "--domain", domain, "--status-period", "0.2"},
                       Temp("deformd_serve.out"));
  const std::string out = Temp("deformctl_status.json");
  ChildProcess status({DEFORMCTL_BIN, "status", "--domain", domain, "--timeout", "30", "--json"},
                      out);
  ASSERT_EQ(status.Wait(kSafety), std::optional<int>(0)) << ReadFile(out);
  const nlohmann::json heartbeat = nlohmann::json::parse(ReadFile(out));
  EXPECT_EQ(heartbeat.at("state"), "serving; heartbeat only (no --config)");
  EXPECT_EQ(heartbeat.at("version"), DEFORMD_VERSION);
  EXPECT_EQ(heartbeat.at("has_map"), false);

  deformd.Signal(signal);
  EXPECT_EQ(deformd.Wait(kSafety), std::optional<int>(0));
  const std::string log = ReadFile(Temp("deformd_serve.out"));
  EXPECT_NE(log.find("deformd: stopping ("), std::string::npos) << log;
}

TEST(ServeStatus, StatusPrintsAHeartbeatAndSigintStopsDeformdWithExitZero) {
  ServeReportAndStop(SIGINT);
}

TEST(ServeStatus, SigtermStopsDeformdWithExitZero) { ServeReportAndStop(SIGTERM); }

TEST(ServeStatus, StatusWithoutDeformdFailsWithMessage) {
  const std::string err = Temp("deformctl_status.err");
  ChildProcess status(
      {DEFORMCTL_BIN, "status", "--domain", std::to_string(kNobodyServes), "--timeout", "0.5"}, "",
      err);
  EXPECT_EQ(status.Wait(kSafety), std::optional<int>(1));
  EXPECT_NE(ReadFile(err).find("deformctl: error: no deformd heartbeat on rt/deformd/status "
                               "within 0.5 s on DDS domain "),
            std::string::npos)
      << ReadFile(err);
}

TEST(ServeStatus, BadOptionsAreRefusedWithMessage) {
  const std::string err = Temp("deformd_bad.err");
  ChildProcess deformd(
      {DEFORMD_BIN, "serve", "--domain", std::to_string(Domain()), "--status-period", "0"}, "",
      err);
  EXPECT_EQ(deformd.Wait(kSafety), std::optional<int>(1));
  EXPECT_NE(ReadFile(err).find("deformd: error: --status-period must be between 0.01 and 3600 "
                               "seconds"),
            std::string::npos)
      << ReadFile(err);
}

}  // namespace
}  // namespace deformd::testing
