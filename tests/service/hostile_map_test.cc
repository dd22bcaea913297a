// Hostile maps through the service's map intake, with a roadmap grown in a real map first (its
// repair is what a map of a few bytes used to blow up): the 2-byte maps, a 20 m block far outside
// the workspace, and 49.5 million free nodes are each answered at once, a refusal names its
// figure, its limit and the configuration key, and the map in force stays planned on.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "deformd/perception/map_intake.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/planners.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

const std::string kScenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml";

struct Fixture {
  explicit Fixture(const std::string& extra_config = "", const std::string& object_extra = "") {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    scenario = LoadScenario(kScenario);
    library_path = ObtainLibrary(scenario, std::nullopt).path;
    roadmap = ::testing::TempDir() + "hostile_map_test.roadmap";
    std::filesystem::remove(roadmap);
    config = ParseServiceConfig(
        "dds: {domain_id: 0, profile: ../fastdds/udp_loopback.xml}\n"
        "objects:\n"
        "  - {id: plate, scenario: ../scenarios/plate-u-hole.yaml, library: " +
            library_path + ", roadmap: " + roadmap + object_extra + "}\n" +
            "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n" + extra_config,
        DEFORMD_SOURCE_DIR "/deploy/config");
  }

  static octomap_msgs::msg::Octomap Message(const std::string& bytes, double resolution) {
    octomap_msgs::msg::Octomap m;
    m.binary(true);
    m.id("OcTree");
    m.resolution(resolution);
    m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
    return m;
  }

  octomap_msgs::msg::Octomap Map() const {
    return Message(perception::EncodeOctomapBinary(ScenarioMap(scenario)), scenario.resolution);
  }

  ValidatedPlanRequest Request(double deadline_s) const {
    ValidatedPlanRequest r;
    r.object = &config.objects[0];
    r.start_constraint = scenario.start.m;
    r.X_WO_start = scenario.start.X_WO;
    r.goal_constraint = scenario.goal.m;
    r.X_WO_goal = scenario.goal.X_WO;
    r.deadline_s = deadline_s;
    r.stream_rate_hz = 50.0;
    return r;
  }

  static PlanContext Now() { return {"client-1", std::chrono::steady_clock::now()}; }

  // A planner whose roadmap was grown in the scenario's map.
  std::unique_ptr<Planners> Grown(std::ostringstream& log) const {
    auto p = std::make_unique<Planners>(config, log);
    EXPECT_TRUE(p->UpdateMap(Map()).accepted);
    const PlanOutcome out = p->Plan(Request(20.0), Now());
    EXPECT_EQ(out.status, deformd::srv::SOLVED) << out.message;
    EXPECT_GT(p->object_figures().at(0).roadmap_nodes, 0u);
    return p;
  }

  Scenario scenario;
  std::string library_path;
  std::string roadmap;
  ServiceConfig config;
};

// Five records, each the first child of the previous: one occupied 20.48 m cube (2^11 leaves of
// 0.01 m) at the tree's far corner, 327 m from the workspace.
std::string FarBlock() {
  std::string s;
  for (int i = 0; i < 4; ++i) s += std::string("\x03\x00", 2);
  return s + std::string("\x02\x00", 2);
}

// 49,493,961 nodes, all free, in 12.4 MB: levels 0..7 complete, then 3.79 million of the depth-8
// nodes split into 8 free leaves.
std::string FortyNineMillionFreeNodes() {
  std::string s;
  std::size_t left = 3'790'000;
  struct Gen {
    std::string& s;
    std::size_t& left;
    void Node(int depth) {
      if (depth == 7) {
        unsigned codes = 0;
        int split = 0;
        for (unsigned i = 0; i < 8; ++i) {
          const bool inner = left > 0;
          if (inner) --left, ++split;
          codes |= (inner ? 3u : 1u) << (2 * i);
        }
        s += static_cast<char>(codes & 0xFF);
        s += static_cast<char>(codes >> 8);
        for (int i = 0; i < split; ++i) s += std::string("\x55\x55", 2);
        return;
      }
      s += std::string("\xFF\xFF", 2);
      for (int i = 0; i < 8; ++i) Node(depth + 1);
    }
  };
  Gen{s, left}.Node(0);
  return s;
}

TEST(HostileMap, EightOccupiedRootChildrenAreClippedAndTheRepairStaysSmall) {
  Fixture f;
  std::ostringstream log;
  auto planners = f.Grown(log);
  const auto r = planners->UpdateMap(Fixture::Message(std::string("\xAA\xAA", 2), 0.01));
  ASSERT_TRUE(r.accepted) << r.error;
  const MapFigures m = planners->map_figures();
  // The service workspace grown by 0.25 m: 2.5 x 2.5 x 2 m.
  EXPECT_GE(m.cost.occupied_volume, 12.5);
  EXPECT_LE(m.cost.occupied_volume, 15.0);
  EXPECT_LT(m.cost.estimated_bytes, std::size_t{160} << 20);
  // Everything the object can reach is occupied: the start collides.
  const PlanOutcome out = planners->Plan(f.Request(5.0), Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::INVALID_REQUEST) << out.message;
  EXPECT_EQ(out.invalid_field, "start_pose") << out.message;
  // And the next real map is planned on again.
  ASSERT_TRUE(planners->UpdateMap(f.Map()).accepted);
  EXPECT_EQ(planners->Plan(f.Request(20.0), Fixture::Now()).status, deformd::srv::SOLVED);
}

TEST(HostileMap, OverTheVolumeLimitTheClippedMapIsRefusedNamingTheKey) {
  Fixture f("map_limits: {max_occupied_volume_m3: 2}\n");
  std::ostringstream log;
  auto planners = f.Grown(log);
  const std::uint64_t version = planners->map_figures().version;
  const auto r = planners->UpdateMap(Fixture::Message(std::string("\xAA\xAA", 2), 0.01));
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.error.find("m^3, over the limit of 2 m^3 (map_limits.max_occupied_volume_m3)"),
            std::string::npos)
      << r.error;
  EXPECT_EQ(planners->map_figures().version, version);
  EXPECT_EQ(planners->Plan(f.Request(20.0), Fixture::Now()).status, deformd::srv::SOLVED);
}

TEST(HostileMap, ARootAloneIsRefusedAndThePreviousMapStays) {
  Fixture f;
  std::ostringstream log;
  auto planners = f.Grown(log);
  const std::uint64_t version = planners->map_figures().version;
  const auto r = planners->UpdateMap(Fixture::Message(std::string(2, '\0'), 0.01));
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.error.find("the tree is its root node alone"), std::string::npos) << r.error;
  EXPECT_EQ(planners->map_figures().version, version);
  EXPECT_EQ(planners->map_figures().last_error, r.error);
  EXPECT_EQ(planners->Plan(f.Request(20.0), Fixture::Now()).status, deformd::srv::SOLVED);
}

TEST(HostileMap, ABlockFarOutsideTheWorkspaceIsClippedAway) {
  // The far block's map knows nothing near the workspace: with unknown space an obstacle no plan
  // could pass there, so this object counts it free to show the roadmap untouched by the block.
  Fixture f("", ", unknown_space: free");
  std::ostringstream log;
  auto planners = f.Grown(log);
  const auto r = planners->UpdateMap(Fixture::Message(FarBlock(), 0.01));
  ASSERT_TRUE(r.accepted) << r.error;
  EXPECT_EQ(planners->map_figures().cost.occupied_leaves, 0u);
  EXPECT_EQ(planners->map_figures().cost.occupied_volume, 0.0);
  // Nothing in the way now: the roadmap answers at once.
  EXPECT_EQ(planners->Plan(f.Request(20.0), Fixture::Now()).status, deformd::srv::SOLVED);
}

TEST(HostileMap, FortyNineMillionFreeNodesAreRefusedBeforeTheyAreDecoded) {
  Fixture f;
  std::ostringstream log;
  auto planners = f.Grown(log);
  const std::uint64_t version = planners->map_figures().version;
  const std::string data = FortyNineMillionFreeNodes();
  ASSERT_NEAR(static_cast<double>(data.size()), 12.4e6, 0.1e6);
  const std::size_t heap = perception::HeapBytesInUse();
  const auto r = planners->UpdateMap(Fixture::Message(data, 0.05));
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.error.find("decoding the map would take about"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("(49493961 nodes), over the limit of 160 MB (map_limits.max_memory_mb)"),
            std::string::npos)
      << r.error;
  if (heap != 0) {
    EXPECT_LT(perception::HeapBytesInUse(), heap + (std::size_t{16} << 20));
  }
  EXPECT_EQ(planners->map_figures().version, version);
}

}  // namespace
}  // namespace deformd::service
