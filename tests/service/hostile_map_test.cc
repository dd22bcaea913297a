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
#include "hostile_maps.h"
#include "scenario_messages.h"
#include "service_config_text.h"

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
        testing::PlateConfigText(library_path, roadmap, object_extra, extra_config),
        DEFORMD_SOURCE_DIR "/deploy/config");
  }

  static octomap_msgs::msg::Octomap Message(const std::string& bytes, double resolution) {
    return testing::BinaryMapMessage(bytes, resolution);
  }

  octomap_msgs::msg::Octomap Map() const {
    return Message(perception::EncodeOctomapBinary(ScenarioMap(scenario)), scenario.resolution);
  }

  ValidatedPlanRequest Request(double deadline_s) const {
    return testing::ScenarioRequest(config.objects[0], scenario, deadline_s);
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

TEST(HostileMap, EightOccupiedRootChildrenAreClippedAndTheRepairStaysSmall) {
  Fixture f;
  std::ostringstream log;
  auto planners = f.Grown(log);
  const auto r = planners->UpdateMap(Fixture::Message(testing::EightOccupiedRootChildren(), 0.01));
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
  const auto r = planners->UpdateMap(Fixture::Message(testing::EightOccupiedRootChildren(), 0.01));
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
  const auto r = planners->UpdateMap(Fixture::Message(testing::RootAlone(), 0.01));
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
  const auto r = planners->UpdateMap(Fixture::Message(testing::FarBlock(), 0.01));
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
  const std::string data = testing::FortyNineMillionFreeNodes();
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
