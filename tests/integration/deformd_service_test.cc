// deformd serving plans over DDS as its own process, each test on its own domain: a plan over
// DDS is the plan `deformctl plan-offline` makes on the same scenario and seed, and after a
// restart the saved roadmap is loaded; a corrupt OctoMap is rejected, the heartbeat says so and
// the next plan uses the previous map; 5 client processes sending 50 requests get exactly 50
// replies, each to its own request; maps arriving while plans run crash nothing, and each reply
// names the map version it used; a solved reply is validated and says its least clearance, and
// every log line opens with its UTC time and level; a request for the first valid path is solved,
// validated, and its reply says it is one and with what length bound.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/service/client.h"
#include "deformd_under_test.h"
#include "domain_ids.h"

namespace deformd::testing {
namespace {

class DeformdService : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    service::LoadProfiles("");
    ASSERT_EQ(OfflineReference().value("status", ""), "solved") << OfflineReference().dump();
  }
};

// "path length 0.922577 m" in a reply message.
double PathLengthIn(const std::string& message) {
  std::smatch m;
  if (!std::regex_search(message, m, std::regex("path length ([0-9.eE+-]+) m"))) return -1.0;
  return std::stod(m[1]);
}

// `deformctl plan --json` for the scenario's start and goal, as its own process.
nlohmann::json PlanWithDeformctl(std::uint32_t domain, const std::string& name) {
  const std::string out = Temp(name + ".json");
  ChildProcess p(ScenarioPlanCommand(DEFORMCTL_BIN, domain,
                                     {"--deadline", "30", "--rate", "50", "--seed", "1",
                                      "--timeout", "60", "--json"}),
                 out);
  const std::optional<int> rc = p.Wait(kSafety);
  EXPECT_TRUE(rc.has_value());
  try {
    return nlohmann::json::parse(ReadFile(out));
  } catch (const std::exception&) {
    ADD_FAILURE() << "deformctl plan printed no JSON: " << ReadFile(out);
    return nlohmann::json::object();
  }
}

void PublishScenarioWithDeformctl(std::uint32_t domain) {
  const std::string out = Temp("publish_map.out");
  ChildProcess p({DEFORMCTL_BIN, "publish-map", "--domain", std::to_string(domain), "--scenario",
                  kScenario, "--timeout", "60"},
                 out);
  ASSERT_EQ(p.Wait(kSafety), std::optional<int>(0)) << ReadFile(out);
}

constexpr const char* kUnboundedMemory = "    max_memory_mb: 4096\n";

TEST_F(DeformdService, PlanOverDdsEqualsPlanOfflineAndTheSavedRoadmapIsLoadedAtRestart) {
  const std::uint32_t domain = kServiceMatchesPlanOffline;
  const nlohmann::json& offline = OfflineReference();
  std::string roadmap;
  std::size_t saved_nodes = 0;
  {
    // plan-offline bounds no memory: the service's object may take what that roadmap takes, so
    // that no eviction makes the two roadmaps differ.
    DeformdUnderTest deformd(domain, "matches_offline", 2, "", "", kUnboundedMemory);
    roadmap = deformd.roadmap();
    PublishScenarioWithDeformctl(domain);
    const nlohmann::json dds = PlanWithDeformctl(domain, "matches_offline_plan");
    EXPECT_EQ(dds.value("status", ""), "SOLVED") << dds.dump();
    EXPECT_EQ(dds.value("map_version", 0), 1);
    EXPECT_EQ(dds.value("distinct_deformations", -1), offline.at("distinct_deformations"));
    EXPECT_EQ(dds.value("roadmap_nodes", -1), offline.at("roadmap").at("nodes"));
    EXPECT_EQ(dds.value("roadmap_edges", -1), offline.at("roadmap").at("edges"));
    EXPECT_NEAR(dds.value("trajectory_duration_s", -1.0), offline.at("duration").get<double>(),
                1e-9);
    EXPECT_NEAR(PathLengthIn(dds.value("message", "")), offline.at("path_length").get<double>(),
                1e-5 * offline.at("path_length").get<double>())
        << dds.value("message", "");
    EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
    const std::string log = deformd.Log();
    std::smatch m;
    ASSERT_TRUE(std::regex_search(log, m, std::regex("roadmap saved to \\S+ \\(([0-9]+) nodes")))
        << log;
    saved_nodes = std::stoul(m[1]);
  }
  // The next start loads that roadmap (with the map it was grown in) and plans on it.
  DeformdUnderTest again(domain, "matches_offline_again", 2, roadmap, "", kUnboundedMemory);
  PublishScenarioWithDeformctl(domain);
  const nlohmann::json warm = PlanWithDeformctl(domain, "matches_offline_warm");
  EXPECT_EQ(warm.value("status", ""), "SOLVED") << warm.dump();
  EXPECT_EQ(warm.value("distinct_deformations", -1), offline.at("distinct_deformations"));
  EXPECT_GE(warm.value("roadmap_nodes", 0u), saved_nodes);
  EXPECT_EQ(again.Stop(), std::optional<int>(0));
  EXPECT_NE(
      again.Log().find("roadmap " + roadmap + " loaded (" + std::to_string(saved_nodes) + " nodes"),
      std::string::npos)
      << again.Log();
}

TEST_F(DeformdService, SolvedRepliesAreValidatedAndEveryLogLineHasTimeAndLevel) {
  const std::uint32_t domain = kServiceValidation;
  DeformdUnderTest deformd(domain, "validation");
  service::Client client("", domain);
  client.SubscribeTrajectory();
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(client.WaitForTrajectoryWriters(1, kSafety));
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value() && status->has_map());

  // Within the first room: validated and streamed, at least the scenario's clearance (2 mm) from
  // every occupied voxel along the whole path. The first chunk that reaches the subscriber is
  // this trajectory's.
  deformd::srv::Plan_Request near = ScenarioRequest();
  near.goal_pose().position().y(-0.15);
  const auto solved = client.Plan(near, kSafety);
  ASSERT_TRUE(solved.has_value());
  ASSERT_EQ(solved->status(), deformd::srv::SOLVED) << solved->message();
  EXPECT_TRUE(solved->validated());
  EXPECT_GE(solved->min_clearance_m(), 0.002);
  EXPECT_NE(solved->trajectory_id(), 0u);
  const auto chunk = client.NextTrajectoryChunk(kSafety);
  ASSERT_TRUE(chunk.has_value());
  EXPECT_EQ(chunk->chunk.trajectory_id(), solved->trajectory_id());
  EXPECT_EQ(chunk->chunk.sequence_number(), 0u);
  ASSERT_FALSE(chunk->chunk.samples().empty());
  EXPECT_EQ(chunk->chunk.samples().front().branch(), 0u);  // the flat plate: the natural branch

  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
  const std::string log = deformd.Log();
  std::istringstream lines(log);
  std::string line;
  const std::regex stamped(
      "^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}\\.[0-9]{6}Z "
      "(info|warning|error) deformd[: ].*");
  std::size_t count = 0;
  while (std::getline(lines, line)) {
    ++count;
    EXPECT_TRUE(std::regex_match(line, stamped)) << line;
  }
  EXPECT_GT(count, 5u) << log;
  EXPECT_TRUE(std::regex_search(
      log,
      std::regex("info deformd: map version 1 accepted \\(OcTree, 0\\.01 m, [0-9]+ bytes; "
                 "decoded and clipped in [0-9.]+ s, snapshot in [0-9.]+ s, roadmaps repaired in "
                 "[0-9.]+ s")))
      << log;
  EXPECT_NE(log.find("roadmap saved to "), std::string::npos) << log;
}

TEST_F(DeformdService, AFirstPathRequestIsSolvedValidatedAndSaysWhatItReturnedAndItsBound) {
  const std::uint32_t domain = kServiceFirstPath;
  DeformdUnderTest deformd(domain, "first_path");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  const auto status = WaitForStatusWhere(client, [](const auto& s) { return s.has_map(); });
  ASSERT_TRUE(status.has_value() && status->has_map());

  // Through the U-hole, the first valid path: solved, validated, and the reply says it is a
  // first path with the length bound the planner proved for it.
  deformd::srv::Plan_Request first = ScenarioRequest();
  first.quality(deformd::srv::FIRST);
  const auto reply = client.Plan(first, kSafety);
  ASSERT_TRUE(reply.has_value());
  ASSERT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_TRUE(reply->validated());
  EXPECT_GT(reply->distinct_deformations(), 1u) << reply->message();
  EXPECT_EQ(reply->quality(), deformd::srv::FIRST);
  EXPECT_EQ(reply->length_bound(), planner::kFirstLengthWeight);
  EXPECT_NE(reply->message().find("the first valid path"), std::string::npos) << reply->message();

  // The same roadmap asked for the best (the zero request's quality): the best, bound 1.
  const auto best = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(best.has_value());
  ASSERT_EQ(best->status(), deformd::srv::SOLVED) << best->message();
  EXPECT_EQ(best->quality(), deformd::srv::BEST);
  EXPECT_EQ(best->length_bound(), 1.0);
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

TEST_F(DeformdService, CorruptOctomapIsRejectedAndTheNextPlanUsesThePreviousMap) {
  const std::uint32_t domain = kServiceCorruptMap;
  DeformdUnderTest deformd(domain, "corrupt_map");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));

  octomap_msgs::msg::Octomap corrupt = ScenarioMap();
  corrupt.data().resize(corrupt.data().size() / 2);  // cut in the middle of the tree
  ASSERT_TRUE(client.PublishMap(corrupt, 1, kSafety));

  // The heartbeat says the map was rejected and version 1 stays in force.
  const auto status =
      WaitForStatusWhere(client, [](const auto& s) { return !s.last_map_error().empty(); });
  ASSERT_TRUE(status.has_value());
  EXPECT_FALSE(status->last_map_error().empty());
  EXPECT_TRUE(status->has_map());
  EXPECT_EQ(status->map_version(), 1u);

  const auto reply = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_EQ(reply->map_version(), 1u);
  EXPECT_TRUE(deformd.Running());
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
  EXPECT_NE(deformd.Log().find("map rejected, version 1 stays in force"), std::string::npos)
      << deformd.Log();
}

TEST_F(DeformdService, ARequestOverMaxStreamsIsAnsweredBusyBeforeItIsPlanned) {
  const std::uint32_t domain = kStreamCap;
  DeformdUnderTest deformd(domain, "stream_cap", 2, "", "", "", "limits: {max_streams: 1}\n");
  service::Client first("", domain);
  service::Client second("", domain);
  ASSERT_TRUE(first.WaitForService(kSafety));
  ASSERT_TRUE(second.WaitForService(kSafety));
  ASSERT_TRUE(first.PublishMap(ScenarioMap(), 1, kSafety));
  ASSERT_TRUE(WaitForStatusWhere(first, [](const auto& s) { return s.has_map(); }));

  // A slow trajectory, so that it is still streaming when the second client asks.
  deformd::srv::Plan_Request slow = ScenarioRequest(30.0);
  slow.velocity_scaling(0.05);
  slow.acceleration_scaling(0.05);
  const auto streaming = first.Plan(slow, kSafety);
  ASSERT_TRUE(streaming.has_value());
  ASSERT_EQ(streaming->status(), deformd::srv::SOLVED) << streaming->message();

  const auto refused = second.Plan(ScenarioRequest(30.0), kSafety);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status(), deformd::srv::BUSY) << refused->message();
  EXPECT_EQ(refused->message(),
            "deformd is busy: all limits.max_streams = 1 places for a stream are taken by other "
            "clients' trajectories, streaming or being planned; try again when one ends");
  EXPECT_EQ(refused->trajectory_id(), 0u);
  EXPECT_EQ(refused->roadmap_nodes(), 0u);  // Refused before the roadmap was searched.

  // The client that holds the place may replace its own stream.
  const auto replacing = first.Plan(ScenarioRequest(30.0), kSafety);
  ASSERT_TRUE(replacing.has_value());
  EXPECT_EQ(replacing->status(), deformd::srv::SOLVED) << replacing->message();
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0)) << deformd.Log();
}

TEST_F(DeformdService, FiveClientProcessesSendFiftyRequestsAndGetFiftyRepliesEachTheirOwn) {
  const std::uint32_t domain = kServiceManyClients;
  DeformdUnderTest deformd(domain, "many_clients");
  // deformd serving first, as in a cell; then the five clients at once.
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  std::vector<std::unique_ptr<ChildProcess>> clients;
  for (int i = 0; i < 5; ++i) {
    clients.push_back(std::make_unique<ChildProcess>(
        std::vector<std::string>{PLAN_CLIENT_BIN, std::to_string(domain), std::to_string(i), "10"},
        Temp("plan_client_" + std::to_string(i) + ".out")));
  }
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(clients[i]->Wait(kSafety), std::optional<int>(0))
        << ReadFile(Temp("plan_client_" + std::to_string(i) + ".out"));
    EXPECT_NE(ReadFile(Temp("plan_client_" + std::to_string(i) + ".out")).find("own 10 matched 10"),
              std::string::npos);
  }
  // The service counted 50 requests and 50 replies.
  const auto status =
      WaitForStatusWhere(client, [](const auto& s) { return s.replies_sent() >= 50; });
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->requests_received(), 50u);
  EXPECT_EQ(status->replies_sent(), 50u);
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
}

TEST_F(DeformdService, MapUpdatesWhilePlansRunCrashNothingAndEachReplyNamesItsMapVersion) {
  const std::uint32_t domain = kServiceMapWhilePlanning;
  DeformdUnderTest deformd(domain, "map_while_planning");
  service::Client client("", domain);
  ASSERT_TRUE(client.WaitForService(kSafety));
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  // Map 1 is in force (decoded and snapshotted on deformd's map thread) before the plans start.
  const auto first = WaitForStatusWhere(client, [](const auto& s) { return s.map_version() >= 1; });
  ASSERT_TRUE(first.has_value());
  ASSERT_EQ(first->map_version(), 1u);
  // Two plans run in their own processes while versions 2 and 3 arrive: a box in a far corner of
  // the second room (it touches nothing the path needs), then the scenario again.
  std::vector<std::unique_ptr<ChildProcess>> plans;
  for (int i = 0; i < 2; ++i) {
    const std::string out = Temp("map_while_planning_" + std::to_string(i) + ".json");
    plans.push_back(std::make_unique<ChildProcess>(
        ScenarioPlanCommand(DEFORMCTL_BIN, domain,
                            {"--deadline", "30", "--rate", "50", "--timeout", "60", "--json"}),
        out));
  }
  perception::Scene corner;
  perception::BoxObstacle box;
  box.size = Eigen::Vector3d(0.04, 0.04, 0.04);
  box.X_WB = planner::Pose::Identity();
  box.X_WB.translation() = Eigen::Vector3d(0.3, 0.32, 0.17);
  corner.boxes.push_back(box);
  ASSERT_TRUE(client.PublishMap(ScenarioMap(corner), 1, kSafety));
  // Maps are "latest wins" (depth 1, as octomap_server publishes them, and deformd's intake keeps
  // only the newest while its map thread waits for a running plan), so a map sent before the one
  // before it was taken would replace it unseen and never get a version of its own. Version 3 is
  // therefore sent once version 2 is in force (which may be only after a plan ends).
  const auto second =
      WaitForStatusWhere(client, [](const auto& s) { return s.map_version() >= 2; });
  ASSERT_TRUE(second.has_value());
  ASSERT_EQ(second->map_version(), 2u);
  ASSERT_TRUE(client.PublishMap(ScenarioMap(), 1, kSafety));
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(plans[i]->Wait(kSafety).has_value());
    const std::string text = ReadFile(Temp("map_while_planning_" + std::to_string(i) + ".json"));
    const nlohmann::json reply = nlohmann::json::parse(text);
    EXPECT_EQ(reply.value("status", ""), "SOLVED") << text;
    EXPECT_GE(reply.value("map_version", 0), 1) << text;
    EXPECT_LE(reply.value("map_version", 0), 3) << text;
  }
  // Once both updates are in force (the heartbeat says so), a plan names version 3.
  const auto status =
      WaitForStatusWhere(client, [](const auto& s) { return s.map_version() == 3; });
  ASSERT_TRUE(status.has_value());
  ASSERT_EQ(status->map_version(), 3u);
  const auto reply = client.Plan(ScenarioRequest(), kSafety);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), deformd::srv::SOLVED) << reply->message();
  EXPECT_EQ(reply->map_version(), 3u);
  EXPECT_TRUE(deformd.Running());
  EXPECT_EQ(deformd.Stop(), std::optional<int>(0));
  const std::string log = deformd.Log();
  EXPECT_NE(log.find("map version 2 accepted"), std::string::npos) << log;
  EXPECT_NE(log.find("map version 3 accepted"), std::string::npos) << log;
}

}  // namespace
}  // namespace deformd::testing
