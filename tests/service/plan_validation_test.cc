// The validation of what deformd streams, without DDS: a SOLVED plan is validated and says so; a
// path that a planner checking collisions coarsely drives through plate-u-hole's wall is refused
// as VALIDATION_FAILED naming the check and the samples it lies between, with no trajectory; a
// sample moved off its path is refused; every sample names the branch of the plate's bow;
// refusals and a path leaving the workspace name the map version and the workspace box in numbers;
// a verdict is reused only for the bit-identical trajectory in the same snapshot and workspace.
#include "deformd/service/plan_validation.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/plan_request.h"
#include "deformd/service/planners.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"
#include "scenario_messages.h"
#include "service_config_text.h"

namespace deformd::service {
namespace {

const std::string kScenarios = DEFORMD_SOURCE_DIR "/deploy/scenarios/";

// plate-u-hole, its object path absolute, optionally with the roadmap's collision checks spaced
// `check_step` apart: at 1 m a local path is checked at its ends only, so it can cross a wall.
std::string ScenarioCopy(const std::string& name, double check_step) {
  std::ifstream in(kScenarios + "plate-u-hole.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s = std::regex_replace(s, std::regex("object: \\.\\./objects/"),
                         "object: " DEFORMD_SOURCE_DIR "/deploy/objects/");
  if (check_step > 0.0) {
    s = std::regex_replace(s, std::regex("\nplanner:\n"),
                           "\nplanner:\n  check_step: " + std::to_string(check_step) + "\n");
  }
  const std::string path = ::testing::TempDir() + name + ".yaml";
  std::ofstream(path) << s;
  return path;
}

struct Fixture {
  explicit Fixture(const std::string& name, double check_step = 0.0) {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    scenario_path = ScenarioCopy(name, check_step);
    scenario = LoadScenario(scenario_path);
    library_path = ObtainLibrary(scenario, std::nullopt).path;  // the fixture's, built once
    roadmap = ::testing::TempDir() + name + ".roadmap";
    std::filesystem::remove(roadmap);
    std::filesystem::remove(roadmap + ".bt");
    config =
        ParseServiceConfig(testing::PlateConfigText(library_path, roadmap, "", "", scenario_path),
                           DEFORMD_SOURCE_DIR "/deploy/config");
  }

  octomap_msgs::msg::Octomap Map() const { return testing::ScenarioMapMessage(scenario); }

  ValidatedPlanRequest Request() const {
    return testing::ScenarioRequest(config.objects[0], scenario, 30.0);
  }

  static PlanContext Now() { return {"client-1", std::chrono::steady_clock::now()}; }

  std::string scenario_path;
  Scenario scenario;
  std::string library_path;
  std::string roadmap;
  ServiceConfig config;
};

TEST(PlanValidation, ASolvedPlanIsValidatedAndSaysItsClearance) {
  Fixture f("validated");
  std::ostringstream log;
  Planners planners(f.config, log);
  ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);
  const PlanOutcome out = planners.Plan(f.Request(), Fixture::Now());
  ASSERT_EQ(out.status, deformd::srv::SOLVED) << out.message;
  EXPECT_TRUE(out.validated);
  // The scenario's clearance, kept along the whole streamed path as the validator measured it.
  ASSERT_TRUE(f.config.objects[0].clearance.has_value());
  EXPECT_GE(out.min_clearance_m, *f.config.objects[0].clearance);
  EXPECT_GT(out.validation_time_s, 0.0);
  EXPECT_LE(out.validation_time_s, out.plan_time_s);
  EXPECT_TRUE(std::regex_search(
      out.message, std::regex("; validated \\([0-9]+ equilibria, [0-9]+ collision checks\\) in "
                              "[0-9.e-]+ s, CPU [0-9.e-]+ s of the reply's [0-9.e-]+ s")))
      << out.message;
}

TEST(PlanValidation, ACoarseCheckStepWidensTheMarginAndRefusesAStartWithinIt) {
  // Collision checks 0.2 m apart along a motion: every check keeps clearance plus that step (so
  // that no path can cross a wall between two checks). The start, 0.07 m from a wall, is refused
  // naming the step.
  Fixture f("coarse_step", 0.2);
  std::ostringstream log;
  Planners planners(f.config, log);
  ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);
  const PlanOutcome out = planners.Plan(f.Request(), Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::INVALID_REQUEST) << out.message;
  EXPECT_EQ(out.invalid_field, "start_pose");
  EXPECT_NE(out.message.find("plus the check step of 0.2 m"), std::string::npos) << out.message;
  EXPECT_EQ(out.trajectory_id, 0u);
}

TEST(PlanValidation, AFailedValidationBecomesAReplyThatStreamsNothing) {
  TrajectoryValidation v;
  v.validated = false;
  v.failed_check = "collision";
  v.where = "between t = 1.000 s and 1.020 s (samples 50-51 of 120), object at (0, 0, 0.1) m";
  v.reason = "segment 3: the object collides with the world";
  v.min_clearance_m = 0.004;
  PlanOutcome out;
  out.status = deformd::srv::SOLVED;
  out.trajectory_id = 7;
  ApplyValidation(v, &out);
  EXPECT_EQ(out.status, deformd::srv::VALIDATION_FAILED);
  EXPECT_FALSE(out.validated);
  EXPECT_EQ(out.min_clearance_m, 0.0);
  EXPECT_EQ(out.trajectory_id, 0u);
  EXPECT_EQ(out.message,
            "the path found failed validation (collision) between t = 1.000 s and 1.020 s "
            "(samples 50-51 of 120), object at (0, 0, 0.1) m: segment 3: the object collides "
            "with the world; nothing was streamed");
}

TEST(PlanValidation, RefusalsNameTheMapVersionAndTheWorkspaceBox) {
  Fixture f("refusals");
  std::ostringstream log;
  Planners planners(f.config, log);
  ASSERT_TRUE(planners.UpdateMap(f.Map()).accepted);

  ValidatedPlanRequest outside = f.Request();
  outside.X_WO_goal.translation().x() = 0.3;  // the flat plate, 0.5 m long, crosses x = 0.35
  PlanOutcome out = planners.Plan(outside, Fixture::Now());
  EXPECT_EQ(out.status, deformd::srv::INVALID_REQUEST) << out.message;
  EXPECT_EQ(out.invalid_field, "goal_pose");
  EXPECT_NE(
      out.message.find("(the object's workspace is [-0.35, 0.35] x [-0.37, 0.37] x [0, 0.2] m)"),
      std::string::npos)
      << out.message;
  EXPECT_EQ(out.map_version, 1u);

  ValidatedPlanRequest from_last = f.Request();
  from_last.start_from_last_trajectory = true;
  out = planners.Plan(from_last, Fixture::Now());
  EXPECT_EQ(out.invalid_field, "start_from_last_trajectory");
  EXPECT_EQ(out.map_version, 1u);
}

// A path of one rigid motion at library deformation `id`, 0.1 m along y in plate-u-hole's first
// room: held edges 3 cm above the floor for a plate bowed up, 3 cm below the ceiling bowed down.
planner::PlannedPath RigidPath(const planner::DeformationLibrary& library, std::size_t id) {
  const planner::Deformation& d = library.deformations().at(id);
  planner::PathSegment seg;
  seg.kind = planner::PathSegment::Kind::kRigid;
  planner::PathState a{d.m, d.x, planner::Pose::Identity()};
  a.X_WO.translation() = Eigen::Vector3d(-0.25, -0.25, d.branch == 0 ? 0.03 : 0.17);
  planner::PathState b = a;
  b.X_WO.translation().y() = -0.15;
  seg.states = {a, b};
  planner::PlannedPath path;
  path.segments.push_back(seg);
  return path;
}

// A world of `scene` rasterised at 0.01 m, as deformd receives its maps.
std::shared_ptr<const perception::WorldSnapshot> World(const perception::Scene& scene) {
  return perception::WorldSnapshot::Build(perception::RasteriseScene(scene, 0.01), {}, {}, nullptr);
}

struct Library {
  Library() {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    scenario = LoadScenario(kScenarios + "plate-u-hole.yaml");
    library = std::make_unique<planner::DeformationLibrary>(planner::DeformationLibrary::Load(
        ObtainLibrary(scenario, std::nullopt).path, planner::MakeModel(scenario.object)));
    world = World({});
  }
  planner::MotionLimits Limits() const { return scenario.limits; }
  // The first deformation of `branch` that is bent (its middle off the held edges' line).
  std::size_t Bent(int branch) const {
    for (std::size_t i = 0; i < library->deformations().size(); ++i) {
      const planner::Deformation& d = library->deformations()[i];
      if (d.branch == branch && d.m[0] < 0.45) return i;
    }
    ADD_FAILURE() << "no bent deformation of branch " << branch;
    return 0;
  }
  Scenario scenario;
  std::unique_ptr<planner::DeformationLibrary> library;
  std::shared_ptr<const perception::WorldSnapshot> world;
};

TEST(PlanValidation, EverySampleNamesTheBranchOfItsBow) {
  Library lib;
  ASSERT_EQ(lib.library->model().num_branches(), 2);
  for (int branch : {0, 1}) {
    const std::size_t id = lib.Bent(branch);
    // As TrajectorySample.idl says: branch 0 bowed towards +z of O, branch 1 towards -z.
    double farthest_z = 0.0;
    for (const Eigen::Vector3d& p : lib.library->deformations()[id].shape.samples) {
      if (std::abs(p.z()) > std::abs(farthest_z)) farthest_z = p.z();
    }
    EXPECT_EQ(farthest_z > 0.0, branch == 0) << "deformation " << id << ": " << farthest_z;
    const StreamedTrajectory streamed =
        PrepareStreamedTrajectory(RigidPath(*lib.library, id), *lib.library, lib.Limits(), 50.0);
    ASSERT_GT(streamed.samples.size(), 2u);
    for (const planner::TrajectorySample& s : streamed.samples) {
      EXPECT_EQ(s.branch, branch) << "deformation " << id << ", t = " << s.t;
    }
    const perception::WorldCollisionChecker checker(lib.world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    const TrajectoryValidation v = ValidateStreamedTrajectory(
        streamed, lib.library->model(), checker, lib.scenario.bounds.workspace);
    EXPECT_TRUE(v.validated) << v.reason;
    EXPECT_TRUE(v.failed_check.empty());
  }
}

TEST(PlanValidation, ASampleOffItsPathIsRefusedNamingIt) {
  Library lib;
  StreamedTrajectory streamed = PrepareStreamedTrajectory(RigidPath(*lib.library, lib.Bent(0)),
                                                          *lib.library, lib.Limits(), 50.0);
  ASSERT_GT(streamed.samples.size(), 5u);
  streamed.samples[3].X_WO.translation().z() += 0.001;  // 1 mm above the validated motion
  const perception::WorldCollisionChecker checker(lib.world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  const TrajectoryValidation v = ValidateStreamedTrajectory(streamed, lib.library->model(), checker,
                                                            lib.scenario.bounds.workspace);
  EXPECT_FALSE(v.validated);
  EXPECT_EQ(v.failed_check, "trajectory");
  EXPECT_EQ(v.reason,
            "segment 0: sample 3 is not on the validated path: its placement is off its rigid "
            "segment's motion");

  PlanOutcome out;
  out.status = deformd::srv::SOLVED;
  out.trajectory_id = 7;
  ApplyValidation(v, &out);
  EXPECT_EQ(out.status, deformd::srv::VALIDATION_FAILED);
  EXPECT_EQ(out.trajectory_id, 0u);
  EXPECT_FALSE(out.validated);
  EXPECT_EQ(out.message.rfind("the path found failed validation (trajectory) between t = ", 0), 0u)
      << out.message;
}

TEST(PlanValidation, ACollisionIsLocatedBetweenTwoSamples) {
  Library lib;
  const planner::PlannedPath path = RigidPath(*lib.library, lib.Bent(0));
  const StreamedTrajectory streamed =
      PrepareStreamedTrajectory(path, *lib.library, lib.Limits(), 50.0);
  // A post from floor to ceiling under the plate's middle, 0.05 m ahead of its leading edge.
  perception::Scene post;
  perception::BoxObstacle box;
  box.size = Eigen::Vector3d(0.02, 0.01, 0.2);
  box.X_WB.translation() = Eigen::Vector3d(-0.05, -0.1, 0.1);
  post.boxes.push_back(box);
  const auto world = World(post);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  const TrajectoryValidation v = ValidateStreamedTrajectory(streamed, lib.library->model(), checker,
                                                            lib.scenario.bounds.workspace);
  ASSERT_FALSE(v.validated);
  EXPECT_EQ(v.failed_check, "collision");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(v.where, m, std::regex("\\(samples ([0-9]+)-([0-9]+) of ")))
      << v.where;
  const std::size_t first = std::stoul(m[1]), last = std::stoul(m[2]);
  EXPECT_EQ(last, first + 1) << v.where;
  EXPECT_GT(first, 0u) << "the start is free; the failure lies on the way: " << v.where;
  EXPECT_NE(v.where.find("between t = "), std::string::npos) << v.where;
}

TEST(PlanValidation, LeavingTheWorkspaceIsRefusedWithTheBoxInNumbers) {
  Library lib;
  planner::PlannedPath path = RigidPath(*lib.library, lib.Bent(0));
  path.segments[0].states.back().X_WO.translation().y() = 0.35;  // the plate's far side at 0.45
  const StreamedTrajectory streamed =
      PrepareStreamedTrajectory(path, *lib.library, lib.Limits(), 50.0);
  const perception::WorldCollisionChecker checker(lib.world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  const TrajectoryValidation v = ValidateStreamedTrajectory(streamed, lib.library->model(), checker,
                                                            lib.scenario.bounds.workspace);
  EXPECT_FALSE(v.validated);
  EXPECT_EQ(v.failed_check, "workspace");
  EXPECT_EQ(v.reason,
            "segment 0: the object leaves the workspace [-0.35 -0.37     0] - [0.35 0.37  0.2] m "
            "at (-0.25 0.375  0.03) m");
}

TEST(PlanValidation, AVerdictIsReusedOnlyForTheSameTrajectoryInTheSameSnapshot) {
  Library lib;
  const StreamedTrajectory streamed = PrepareStreamedTrajectory(
      RigidPath(*lib.library, lib.Bent(0)), *lib.library, lib.Limits(), 50.0);
  const auto bvh = std::make_shared<perception::ShapeBvhCache>();
  const perception::WorldCollisionChecker checker(lib.world, bvh);
  const planner::Box3& workspace = lib.scenario.bounds.workspace;
  ValidationCache cache;

  const TrajectoryValidation first = ValidateStreamedTrajectory(
      streamed, lib.library->model(), checker, workspace, lib.world, &cache);
  ASSERT_TRUE(first.validated) << first.reason;
  EXPECT_FALSE(first.reused);
  EXPECT_GT(first.collision_checks, 0u);
  EXPECT_EQ(cache.size(), 1u);

  const TrajectoryValidation again = ValidateStreamedTrajectory(
      streamed, lib.library->model(), checker, workspace, lib.world, &cache);
  EXPECT_TRUE(again.validated);
  EXPECT_TRUE(again.reused);
  EXPECT_EQ(again.collision_checks, 0u);
  EXPECT_EQ(again.min_clearance_m, first.min_clearance_m);

  // One bit of one planner state differs: validated anew.
  StreamedTrajectory other = streamed;
  double& coordinate = other.path.segments[0].states[1].x[0];
  coordinate = std::nextafter(coordinate, 1.0);
  const TrajectoryValidation changed = ValidateStreamedTrajectory(
      other, lib.library->model(), checker, workspace, lib.world, &cache);
  EXPECT_FALSE(changed.reused);
  EXPECT_GT(changed.collision_checks, 0u);

  // Another workspace: validated anew.
  planner::Box3 wider = workspace;
  wider.max().x() += 0.01;
  EXPECT_FALSE(
      ValidateStreamedTrajectory(streamed, lib.library->model(), checker, wider, lib.world, &cache)
          .reused);

  // A snapshot of the same scene built anew is another snapshot: validated anew, and the post
  // added there is found.
  perception::Scene post;
  perception::BoxObstacle box;
  box.size = Eigen::Vector3d(0.02, 0.01, 0.2);
  box.X_WB.translation() = Eigen::Vector3d(-0.05, -0.1, 0.1);
  post.boxes.push_back(box);
  const auto blocked = World(post);
  const perception::WorldCollisionChecker blocked_checker(blocked, bvh);
  const TrajectoryValidation there = ValidateStreamedTrajectory(
      streamed, lib.library->model(), blocked_checker, workspace, blocked, &cache);
  EXPECT_FALSE(there.reused);
  EXPECT_FALSE(there.validated);
  EXPECT_EQ(there.failed_check, "collision");
  // A failed verdict is not kept: asked again, it is validated again.
  EXPECT_FALSE(ValidateStreamedTrajectory(streamed, lib.library->model(), blocked_checker,
                                          workspace, blocked, &cache)
                   .reused);

  // Once its snapshot is gone an entry never matches (nor a new snapshot at the same address).
  ValidationCache own;
  {
    const auto gone = World({});
    const perception::WorldCollisionChecker gone_checker(gone, bvh);
    ASSERT_TRUE(ValidateStreamedTrajectory(streamed, lib.library->model(), gone_checker, workspace,
                                           gone, &own)
                    .validated);
    EXPECT_EQ(own.size(), 1u);
  }
  const auto fresh = World({});
  const perception::WorldCollisionChecker fresh_checker(fresh, bvh);
  EXPECT_FALSE(ValidateStreamedTrajectory(streamed, lib.library->model(), fresh_checker, workspace,
                                          fresh, &own)
                   .reused);
  EXPECT_EQ(own.size(), 1u);  // the gone snapshot's entry dropped, the fresh one's kept.
}

}  // namespace
}  // namespace deformd::service
