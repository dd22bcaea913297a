// The planning behind the plan service, in one process without DDS: NO_MAP before the first map,
// a corrupt map rejected with the previous one kept, a goal in the wall refused naming goal_pose,
// start_from_last_trajectory without a streamed trajectory refused naming it, a deadline that runs
// out answered DEADLINE, a request whose object another plan holds until its deadline answered
// DEADLINE then, and a roadmap saved at stop loaded by the next start.
#include "deformd/service/planners.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "scenario_messages.h"
#include "service_config_text.h"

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
    config = ParseServiceConfig(testing::PlateConfigText(library_path, roadmap),
                                DEFORMD_SOURCE_DIR "/deploy/config");
  }

  octomap_msgs::msg::Octomap Map() const { return testing::ScenarioMapMessage(scenario); }

  ValidatedPlanRequest Request(double deadline_s = 30.0) const {
    return testing::ScenarioRequest(config.objects[0], scenario, deadline_s);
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
  EXPECT_EQ(out.message.rfind("goal_pose: goal the object is in collision with the world there: "
                              "it meets the occupied voxel centred at (",
                              0),
            0u)
      << out.message;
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

// Two objects that name one library file for one object share one loaded library; each keeps
// its own roadmap, budget and memory bound, and the heartbeat shows what each roadmap holds.
TEST(Planners, ObjectsNamingOneLibraryShareItAndReportTheirMemory) {
  Fixture f;
  const ServiceConfig config = ParseServiceConfig(
      "dds: {domain_id: 0, profile: ../fastdds/udp_loopback.xml}\n"
      "objects:\n"
      "  - {id: plate, scenario: ../scenarios/plate-u-hole.yaml, library: " +
          f.library_path + ", roadmap: " + f.roadmap + "}\n" +
          "  - {id: small, scenario: ../scenarios/plate-u-hole.yaml, library: " + f.library_path +
          ", roadmap: " + f.roadmap + ".small, max_memory_mb: 32, budget: {max_new_nodes: 50}}\n" +
          "workspace: {min: [-1, -1, 0], max: [1, 1, 1.5]}\n",
      DEFORMD_SOURCE_DIR "/deploy/config");
  std::ostringstream log;
  Planners planners(config, log);
  EXPECT_NE(log.str().find("object 'small': library " + f.library_path + " shared with 'plate'"),
            std::string::npos)
      << log.str();
  EXPECT_EQ(log.str().find("library " + f.library_path + " loaded"),
            log.str().rfind("library " + f.library_path + " loaded"))
      << "loaded twice: " << log.str();
  ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);

  ValidatedPlanRequest plate = f.Request();
  plate.object = &config.objects[0];
  EXPECT_EQ(planners.Plan(plate, Fixture::Now()).status, deformd::srv::SOLVED);
  ValidatedPlanRequest small = f.Request();
  small.object = &config.objects[1];
  const PlanOutcome out = planners.Plan(small, Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::NO_PATH) << out.message;
  EXPECT_NE(
      out.message.find("the request's node budget ran out (50 nodes added, max_new_nodes 50)"),
      std::string::npos)
      << out.message;

  const std::vector<ObjectFigures> figures = planners.object_figures();
  ASSERT_EQ(figures.size(), 2u);
  EXPECT_EQ(figures[0].max_memory_bytes, std::uint64_t{kDefaultMaxMemoryMb} << 20);
  EXPECT_EQ(figures[1].max_memory_bytes, std::uint64_t{32} << 20);
  EXPECT_GT(figures[0].memory_bytes, figures[1].memory_bytes);  // the solved one grew more
  EXPECT_GT(figures[1].memory_bytes, 0u);
  EXPECT_LE(figures[1].memory_bytes, figures[1].max_memory_bytes);
}

// The doorway world of the planner's roadmap_budget_test, as an OctoMap: two halves of a low room
// joined by a doorway, and a sealed cell in the right half whose start cannot connect.
octomap_msgs::msg::Octomap DoorwayMap() {
  perception::Scene scene;
  auto box = [&](Eigen::Vector3d lo, Eigen::Vector3d hi) {
    perception::BoxObstacle b;
    b.size = hi - lo;
    b.X_WB.translation() = 0.5 * (lo + hi);
    scene.boxes.push_back(b);
  };
  box({-0.02, -0.5, 0.0}, {0.02, -0.2, 0.4});
  box({-0.02, 0.2, 0.0}, {0.02, 0.5, 0.4});
  box({0.38, 0.18, 0.0}, {0.42, 0.5, 0.4});
  box({0.42, 0.18, 0.0}, {1.0, 0.22, 0.4});
  // The room seen whole, as a sensor marks what it sees: free where nothing is.
  const planner::Box3 seen(Eigen::Vector3d(-1.2, -0.7, -0.1), Eigen::Vector3d(1.2, 0.7, 0.6));
  const std::string bytes =
      perception::EncodeOctomapBinary(perception::RasteriseScene(scene, 0.02, seen));
  octomap_msgs::msg::Octomap m;
  m.binary(true);
  m.id("OcTree");
  m.resolution(0.02);
  m.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  return m;
}

// A solved request; one whose start cannot connect spends its node budget at the roadmap's cap;
// the first one again solves, and still does after a save at stop and a load at the next start.
TEST(Planners, ARequestThatCannotConnectLeavesAQueryThatSolvedSolving) {
  Fixture f;
  const std::string roadmap = f.roadmap + ".doorway";
  std::filesystem::remove(roadmap);
  const ServiceConfig config = ParseServiceConfig(
      "dds: {domain_id: 0, profile: ../fastdds/udp_loopback.xml}\n"
      "objects:\n"
      "  - {id: plate, object_file: ../objects/paper-steel-plate.yaml, library: " +
          f.library_path + ", roadmap: " + roadmap +
          ", budget: {max_nodes: 1500, max_new_nodes: 1000}}\n" +
          "workspace: {min: [-1, -0.5, 0.0], max: [1, 0.5, 0.4]}\n",
      DEFORMD_SOURCE_DIR "/deploy/config");
  auto request = [&](double start_x, double start_y) {
    ValidatedPlanRequest r;
    r.object = &config.objects[0];
    r.start_constraint = r.goal_constraint = Eigen::VectorXd::Constant(1, 0.5);
    r.X_WO_start =
        planner::PoseFromXyzRpy(Eigen::Vector3d(start_x, start_y, 0.15), Eigen::Vector3d::Zero());
    r.X_WO_goal =
        planner::PoseFromXyzRpy(Eigen::Vector3d(0.1, -0.3, 0.15), Eigen::Vector3d::Zero());
    r.deadline_s = 60.0;
    r.stream_rate_hz = 50.0;
    return r;
  };
  const ValidatedPlanRequest doorway = request(-0.8, 0.0), cell = request(0.48, 0.37);
  {
    std::ostringstream log;
    Planners planners(config, log);
    ASSERT_TRUE(planners.UpdateMap(DoorwayMap()).accepted);
    PlanOutcome out = planners.Plan(doorway, Fixture::Now());
    ASSERT_EQ(out.status, deformd::srv::SOLVED) << out.message;
    out = planners.Plan(cell, Fixture::Now());
    ASSERT_EQ(out.status, deformd::srv::NO_PATH) << out.message;
    EXPECT_NE(out.message.find("node budget ran out (1000 nodes added"), std::string::npos)
        << out.message;
    EXPECT_LE(planners.object_figures().at(0).roadmap_nodes, 1500u);
    out = planners.Plan(doorway, Fixture::Now());
    EXPECT_EQ(out.status, deformd::srv::SOLVED) << out.message;
    planners.SaveRoadmaps(log);
  }
  std::ostringstream log;
  Planners again(config, log);
  ASSERT_NE(log.str().find("roadmap " + roadmap + " loaded"), std::string::npos) << log.str();
  ASSERT_TRUE(again.UpdateMap(DoorwayMap()).accepted);
  EXPECT_LE(again.object_figures().at(0).roadmap_nodes, 1500u);
  const PlanOutcome out = again.Plan(doorway, Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::SOLVED) << out.message;
}

TEST(Planners, ARequestWhoseObjectIsBusyUntilItsDeadlineIsAnsweredDeadlineAtOnce) {
  Fixture f;
  std::ostringstream log;
  Planners planners(f.config, log);
  // The U-shaped opening closed: the scenario's request searches until its deadline.
  perception::Scene closed;
  perception::BoxObstacle wall;
  wall.size = Eigen::Vector3d(0.7, 0.02, 0.2);
  wall.X_WB.translation() = Eigen::Vector3d(0.0, 0.0, 0.1);
  closed.boxes.push_back(wall);
  const std::string bytes = perception::EncodeOctomapBinary(ScenarioMap(f.scenario, closed));
  octomap_msgs::msg::Octomap map = f.Map();
  map.data(std::vector<std::int8_t>(bytes.begin(), bytes.end()));
  ASSERT_TRUE(planners.UpdateMap(map).accepted);

  std::atomic<bool> long_done{false};
  PlanOutcome long_out;
  std::thread long_plan([&] {
    long_out = planners.Plan(f.Request(5.0), Fixture::Now());
    long_done = true;
  });
  // Short requests until one finds the roadmap taken (the first may take it before the long one).
  PlanOutcome out;
  bool busy = false;
  while (!busy && !long_done) {
    out = planners.Plan(f.Request(0.2), Fixture::Now());
    busy = out.message.find("was busy") != std::string::npos;
  }
  const bool long_still_planning = !long_done;
  long_plan.join();
  EXPECT_TRUE(long_still_planning) << long_out.message;
  EXPECT_EQ(out.status, deformd::srv::DEADLINE) << out.message;
  EXPECT_EQ(out.message,
            "no path within the deadline of 0.2 s: object 'plate' was busy with another plan or a "
            "map update until the deadline");
  EXPECT_EQ(out.map_version, 1u);
  EXPECT_EQ(out.roadmap_nodes, 0u);  // it never reached the roadmap
  EXPECT_NE(long_out.status, deformd::srv::SOLVED) << long_out.message;
}

}  // namespace
}  // namespace deformd::service
