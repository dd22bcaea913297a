// deformd serve with a workspace roadmap (deformctl precompute --scenario), each its own process
// over DDS: the roadmap is loaded at start, the first map is applied to it as a change from the
// empty map and a plan on that map is solved and validated; a damaged file is refused with the
// reason, and deformd plans without it.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>

#include "child_process.h"
#include "deformd/service/client.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

// `deformctl precompute --scenario plate-u-hole` with the service tests' library, 300 nodes.
std::string PrecomputedRoadmap(const std::string& name) {
  const std::string library = OfflineReference().value("/library/path"_json_pointer, "");
  const std::string path = Temp(name + ".workspace.roadmap");
  const std::string out = Temp(name + "_precompute.out");
  ChildProcess p({DEFORMCTL_BIN, "precompute", "--scenario", kScenario, "--library", library,
                  "--out", path, "--nodes", "300"},
                 out);
  EXPECT_EQ(p.Wait(std::chrono::seconds(300)), std::optional<int>(0)) << ReadFile(out);
  EXPECT_NE(ReadFile(out).find("workspace roadmap " + path + " (grown with no map)"),
            std::string::npos)
      << ReadFile(out);
  return path;
}

// Waits (within the safety net) until the log holds `text`.
bool LogShows(const DeformdUnderTest& deformd, const std::string& text) {
  const auto until = std::chrono::steady_clock::now() + kSafety;
  while (std::chrono::steady_clock::now() < until) {
    if (deformd.Log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(WorkspaceRoadmap, ServeLoadsItAndSolvesOnAMapItHasNeverSeen) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kWorkspaceRoadmapUdp, kWorkspaceRoadmapShm);
  const std::string roadmap = PrecomputedRoadmap("served_" + std::to_string(domain));
  DeformdUnderTest deformd(domain, "workspace", 2, "", "",
                           "    workspace_roadmap: " + roadmap + "\n");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  EXPECT_TRUE(LogShows(deformd, "workspace roadmap " + roadmap + " loaded (")) << deformd.Log();
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value() && status->has_map());
  const auto reply = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(reply.has_value());
  ASSERT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_TRUE(reply->validated());
  EXPECT_GE(reply->min_clearance_m(), 0.002);
  EXPECT_GE(reply->roadmap_nodes(), 300u);  // the workspace roadmap's nodes, and any growth.
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

TEST(WorkspaceRoadmap, ServeRefusesADamagedOneSayingWhyAndPlansWithoutIt) {
  service::LoadProfiles("");
  const std::uint32_t domain =
      DomainForProfile(kWorkspaceRoadmapRefusedUdp, kWorkspaceRoadmapRefusedShm);
  const std::string good = PrecomputedRoadmap("refused_" + std::to_string(domain));
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 1000u);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x5a);
  const std::string damaged = good + ".damaged";
  std::ofstream(damaged, std::ios::binary) << bytes;
  DeformdUnderTest deformd(domain, "workspace_refused", 2, "", "",
                           "    workspace_roadmap: " + damaged + "\n");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  EXPECT_TRUE(LogShows(
      deformd, "workspace roadmap " + damaged + " refused: corrupt (checksum mismatch); not used"))
      << deformd.Log();
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value() && status->has_map());
  // Within the first room: grown in the map, as without a workspace roadmap.
  deformd::srv::Plan_Request near = ScenarioRequest();
  near.goal_pose().position().y(-0.15);
  const auto reply = client.Plan(near, kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
