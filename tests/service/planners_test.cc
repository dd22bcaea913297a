// The planning behind the plan service, in one process without DDS: NO_MAP before the first map,
// a corrupt map rejected with the previous one kept, a goal in the wall refused naming goal_pose,
// start_from_last_trajectory without a streamed trajectory refused naming it, a deadline that runs
// out answered DEADLINE, and a roadmap saved at stop loaded by the next start.
#include "deformd/service/planners.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

const std::string kScenario = DEFORMD_SOURCE_DIR "/deploy/scenarios/plate-u-hole.yaml";

struct Fixture {
  Fixture() {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    scenario = LoadScenario(kScenario);
    library_path = ObtainLibrary(scenario, std::nullopt).path;  // built once into the cache
    roadmap = ::testing::TempDir() + "planners_test.roadmap";
    std::filesystem::remove(roadmap);
    std::filesystem::remove(roadmap + ".bt");
    config = ParseServiceConfig(
        "dds: {domain_id: 0, profile: ../fastdds/udp_loopback.xml}\n"
        "objects:\n"
        "  - {id: plate, scenario: ../scenarios/plate-u-hole.yaml, library: " +
            library_path + ", roadmap: " + roadmap + "}\n" +
            "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n",
        DEFORMD_SOURCE_DIR "/deploy/config");
  }

  octomap_msgs::msg::Octomap Map() const {
    const std::string bytes = perception::EncodeOctomapBinary(
        perception::RasteriseScene(scenario.obstacles, scenario.resolution));
    octomap_msgs::msg::Octomap m;
    m.binary(true);
    m.id("OcTree");
    m.resolution(scenario.resolution);
    m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
    return m;
  }

  ValidatedPlanRequest Request(double deadline_s = 30.0) const {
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

  Scenario scenario;
  std::string library_path;
  std::string roadmap;
  ServiceConfig config;
};

TEST(Planners, NoMapBeforeTheFirstMapAndACorruptMapKeepsThePrevious) {
  Fixture f;
  std::ostringstream log;
  Planners planners(f.config, log);
  EXPECT_NE(log.str().find("library " + f.library_path + " loaded"), std::string::npos)
      << log.str();
  PlanOutcome out = planners.Plan(f.Request(), Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::NO_MAP);
  EXPECT_EQ(out.message, "no map yet: deformd plans once an OctoMap arrives on rt/octomap_binary");
  EXPECT_FALSE(planners.map_figures().has_map);

  EXPECT_TRUE(planners.UpdateMap(f.Map()).accepted);
  octomap_msgs::msg::Octomap corrupt = f.Map();
  corrupt.data().resize(corrupt.data().size() / 2);
  const auto rejected = planners.UpdateMap(corrupt);
  EXPECT_FALSE(rejected.accepted);
  const MapFigures m = planners.map_figures();
  EXPECT_TRUE(m.has_map);
  EXPECT_EQ(m.version, 1u);
  EXPECT_EQ(m.last_error, rejected.error);
  EXPECT_FALSE(m.last_error.empty());
  EXPECT_EQ(m.rejected, 1u);
}

TEST(Planners, RefusalsNameTheFieldAndAnExhaustedDeadlineIsDeadline) {
  Fixture f;
  std::ostringstream log;
  Planners planners(f.config, log);
  ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);

  ValidatedPlanRequest in_wall = f.Request();
  in_wall.X_WO_goal.translation().y() = 0.0;  // the plate, flat, inside the wall between the rooms
  PlanOutcome out = planners.Plan(in_wall, Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::INVALID_REQUEST) << out.message;
  EXPECT_EQ(out.invalid_field, "goal_pose");
  EXPECT_EQ(out.message, "goal_pose: goal the object is in collision with the world there");
  EXPECT_EQ(out.map_version, 1u);

  ValidatedPlanRequest from_last = f.Request();
  from_last.start_from_last_trajectory = true;
  out = planners.Plan(from_last, Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::INVALID_REQUEST);
  EXPECT_EQ(out.invalid_field, "start_from_last_trajectory");

  out = planners.Plan(f.Request(1e-4), Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::DEADLINE) << out.message;
  EXPECT_EQ(out.message.rfind("no path within the deadline of 0.0001 s", 0), 0u) << out.message;
}

TEST(Planners, ARoadmapSavedAtStopIsLoadedByTheNextStart) {
  Fixture f;
  std::size_t nodes = 0;
  {
    std::ostringstream log;
    Planners planners(f.config, log);
    ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);
    planners.Plan(f.Request(0.3), Fixture::Now());  // grows the roadmap a little
    nodes = planners.object_figures().at(0).roadmap_nodes;
    ASSERT_GT(nodes, 0u);
    planners.SaveRoadmaps(log);
    EXPECT_NE(
        log.str().find("roadmap saved to " + f.roadmap + " (" + std::to_string(nodes) + " nodes"),
        std::string::npos)
        << log.str();
  }
  // One file: the roadmap and the map it was checked in.
  EXPECT_FALSE(std::filesystem::exists(f.roadmap + ".bt"));
  std::ostringstream log;
  Planners again(f.config, log);
  EXPECT_NE(log.str().find("roadmap " + f.roadmap + " loaded (" + std::to_string(nodes) + " nodes"),
            std::string::npos)
      << log.str();
  EXPECT_NE(log.str().find("its checks stand where the next map is unchanged"), std::string::npos)
      << log.str();
  ASSERT_TRUE(again.UpdateMap(f.Map()).accepted);
  EXPECT_EQ(again.object_figures().at(0).roadmap_nodes, nodes);
}

}  // namespace
}  // namespace deformd::service
