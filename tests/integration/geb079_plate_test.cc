// The steel plate on the real scan geb079 (deploy/scenarios/geb079-plate.yaml), deformd serving it
// as its own process over DDS (ctest runs this once per profile), the scan published as a .bt
// file's tree: corridor to room through a doorway is SOLVED, validated, with the least clearance
// along the streamed path at least the configured one (the default, one voxel of 0.08 m; then the
// object configured with clearance: 0.05); a goal in space the sensor never observed is refused
// as INVALID_REQUEST naming goal_pose.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/service/client.h"
#include "deformd_under_test.h"
#include "domain_ids.h"
#include "profile_under_test.h"

namespace deformd::testing {
namespace {

const std::string kGeb079Scenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/geb079-plate.yaml";
const std::string kGeb079Map = DEFORMD_SOURCE_DIR "/data/octomap/geb079.bt";
// The service's workspace: the corridor near the doorway and the room behind it, to x = 4.2 m.
const std::string kGeb079Workspace = "{min: [2.3, -2.7, 0.45], max: [4.2, -0.3, 0.95]}";

// The library file of geb079-plate: `deformctl plan-offline --json` on it, with the build tree's
// cache (its fixture built the library there), run once per test program.
const std::string& Geb079Library() {
  static const std::string library = [] {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    const std::string out = Temp("geb079_offline_" + std::to_string(getpid()) + ".json");
    ChildProcess p({DEFORMCTL_BIN, "plan-offline", "--scenario", kGeb079Scenario, "--json"}, out);
    if (p.Wait(std::chrono::seconds(300)) != std::optional<int>(0)) {
      ADD_FAILURE() << "plan-offline failed: " << ReadFile(out);
      return std::string();
    }
    return nlohmann::json::parse(ReadFile(out)).value("/library/path"_json_pointer, "");
  }();
  return library;
}

// The scan as `deformctl publish-map geb079.bt` sends it: the file's tree as binary data.
octomap_msgs::msg::Octomap Geb079Map() {
  const perception::DecodeResult decoded = perception::ReadOctomapFile(kGeb079Map);
  EXPECT_TRUE(decoded.ok()) << decoded.error;
  octomap_msgs::msg::Octomap m;
  if (!decoded.ok()) return m;
  const std::string bytes = perception::EncodeOctomapBinary(*decoded.map);
  m.header().frame_id("map");
  m.binary(true);
  m.id("OcTree");
  m.resolution(0.08);
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

// geb079-plate with its workspace reaching x = 4.2 m, past the room's east wall, where no ray
// of the sensor ever reached (the file's relative paths made absolute, as it is written to TMP).
std::string WideGeb079Scenario(std::uint32_t domain) {
  std::ifstream in(kGeb079Scenario);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = std::regex_replace(text.str(), std::regex("object: \\.\\./objects/"),
                                     "object: " DEFORMD_SOURCE_DIR "/deploy/objects/");
  s = std::regex_replace(s, std::regex("file: \\.\\./\\.\\./data/"),
                         "file: " DEFORMD_SOURCE_DIR "/data/");
  const std::string ws = "  max: [3.5, -0.3, 0.95]";
  EXPECT_NE(s.find(ws), std::string::npos);
  s = std::regex_replace(s, std::regex("  max: \\[3\\.5, -0\\.3, 0\\.95\\]"),
                         "  max: [4.2, -0.3, 0.95]");
  const std::string path = Temp("geb079_wide_" + std::to_string(domain) + ".yaml");
  std::ofstream(path) << s;
  return path;
}

// Publishes the scan and waits until deformd has it in force.
void PublishGeb079(service::Client& client) {
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(client.PublishMap(Geb079Map(), 1, kSafety));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value() && status->has_map());
}

// Corridor to room: SOLVED and validated with the least clearance at least `clearance`.
void ExpectDoorwaySolved(service::Client& client, double clearance) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto reply = client.Plan(ScenarioRequest(30.0, kGeb079Scenario), kSafety);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(reply.has_value());
  ASSERT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_TRUE(reply->validated());
  EXPECT_GE(reply->min_clearance_m(), clearance) << reply->message();
  EXPECT_NE(reply->trajectory_id(), 0u);
  EXPECT_EQ(reply->map_version(), 1u);
  std::cout << "clearance " << clearance << " m: reply in " << seconds << " s, least clearance "
            << reply->min_clearance_m() << " m, " << reply->roadmap_nodes()
            << " nodes: " << reply->message() << "\n";
}

TEST(Geb079Plate, DoorwaySolvedWithClearanceOverDdsAndAnUnobservedGoalRefused) {
  service::LoadProfiles("");
  const std::uint32_t domain = DomainForProfile(kGeb079PlateUdp, kGeb079PlateShm);
  ASSERT_FALSE(Geb079Library().empty());
  {
    // The default clearance: one voxel.
    DeformdUnderTest deformd(domain, "geb079_default", 1, "", "", "", "", kGeb079Scenario,
                             Geb079Library(), kGeb079Workspace);
    service::Client client("", domain);
    PublishGeb079(client);
    ExpectDoorwaySolved(client, 0.08);
    EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
  }
  // The object configured with clearance: 0.05, on the workspace reaching past the east wall.
  DeformdUnderTest deformd(domain, "geb079_5cm", 1, "", "", "    clearance: 0.05\n", "",
                           WideGeb079Scenario(domain), Geb079Library(), kGeb079Workspace);
  service::Client client("", domain);
  PublishGeb079(client);
  ExpectDoorwaySolved(client, 0.05);

  // Behind the room's east wall: space the map does not know.
  deformd::srv::Plan_Request unobserved = ScenarioRequest(30.0, kGeb079Scenario);
  unobserved.goal_pose().position().x(3.9);
  unobserved.goal_pose().position().y(-2.65);
  unobserved.goal_pose().position().z(0.7);
  const auto refused = client.Plan(unobserved, kSafety);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status(), deformd::srv::INVALID_REQUEST) << refused->message();
  EXPECT_EQ(refused->invalid_field(), "goal_pose");
  EXPECT_EQ(refused->message().rfind("goal_pose: goal the object is in space the map does not "
                                     "know (unknown space counts as occupied)",
                                     0),
            0u)
      << refused->message();
  EXPECT_FALSE(refused->validated());
  EXPECT_EQ(refused->trajectory_id(), 0u);
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

}  // namespace
}  // namespace deformd::testing
