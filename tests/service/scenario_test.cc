// The shipped scenarios end to end: scenario file, library (built once per test binary into a
// temporary cache), rasterised OctoMap, FCL checker, roadmap, independent validator; and the
// refusals a user sees from a bad scenario or from deformctl plan-offline.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "deformd/perception/collision_checker.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

std::string Scenarios() { return std::string(DEFORMD_SOURCE_DIR) + "/deploy/scenarios/"; }

// One library per object for the whole test binary, built into a temporary cache.
const ScenarioLibrary& Library(const Scenario& s) {
  static std::map<std::string, std::unique_ptr<ScenarioLibrary>>* libraries = [] {
    setenv("DEFORMD_CACHE_DIR", (::testing::TempDir() + "/deformd-cache").c_str(), 1);
    return new std::map<std::string, std::unique_ptr<ScenarioLibrary>>();
  }();
  std::unique_ptr<ScenarioLibrary>& lib = (*libraries)[s.object_file];
  if (!lib) lib = std::make_unique<ScenarioLibrary>(ObtainLibrary(s, std::nullopt));
  return *lib;
}

// Every shipped scenario (one cached library per object serves them).
class ShippedScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScenario, IsSolvedForTenSeedsAndEveryPathValidates) {
  const Scenario s = LoadScenario(Scenarios() + GetParam() + ".yaml");
  const ScenarioLibrary& lib = Library(s);
  const auto world = BuildScenarioWorld(s);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    planner::RoadmapPlanner planner(*lib.library, s.bounds, s.roadmap, s.resolution, seed);
    const planner::PlanResult r = planner.Plan(ScenarioQuery(s), checker);
    ASSERT_TRUE(r.solved()) << "seed " << seed << ": " << r.message;
    const planner::ValidationReport v =
        planner::ValidatePath(r.path, lib.library->model(), checker, s.bounds.workspace);
    EXPECT_TRUE(v.valid) << "seed " << seed << ": " << v.reason;
    EXPECT_GT(r.stats.distinct_deformations, 1) << "seed " << seed;
  }
}

TEST_P(ShippedScenario, NeedsDeformation) {
  const Scenario s = LoadScenario(Scenarios() + GetParam() + ".yaml");
  const ScenarioLibrary& lib = Library(s);
  const auto world = BuildScenarioWorld(s);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  planner::RoadmapOptions rigid = s.roadmap;
  rigid.rigid = true;
  planner::RoadmapPlanner planner(*lib.library, s.bounds, rigid, s.resolution, s.seed);
  const planner::PlanResult r = planner.Plan(ScenarioQuery(s), checker);
  EXPECT_EQ(r.status, planner::PlanStatus::kNoPath) << r.message;
  if (s.bounds.origin.min() == s.bounds.origin.max() && s.roadmap.placements_per_deformation == 1) {
    // The pipe's fixed end (§5.3) leaves a rigid pipe one configuration, its start: nothing to
    // spend a budget on, and no path, since the goal is another deformation.
    EXPECT_LE(r.stats.nodes, 2u) << r.message;
  } else {
    EXPECT_GE(r.stats.collision_checks, s.budget.max_collision_checks);
  }
}

INSTANTIATE_TEST_SUITE_P(Plate, ShippedScenario, ::testing::Values("plate-u-hole", "plate-hinges"));
INSTANTIATE_TEST_SUITE_P(SplinePlate, ShippedScenario, ::testing::Values("ship-box"));
INSTANTIATE_TEST_SUITE_P(SpringPipe, ShippedScenario, ::testing::Values("pipe-base"));

std::string WriteVariant(const std::string& name, const std::string& from, const std::string& to) {
  std::ifstream in(Scenarios() + "plate-u-hole.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const auto at = yaml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  yaml.replace(at, from.size(), to);
  // Keep the object path valid from the temporary folder.
  const std::string object = "object: ../objects/paper-steel-plate.yaml";
  yaml.replace(
      yaml.find(object), object.size(),
      "object: " + std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/paper-steel-plate.yaml");
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream(path) << yaml;
  return path;
}

std::string Refusal(const std::string& path) {
  try {
    LoadScenario(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ScenarioTest, RefusesAWrongFieldNamingIt) {
  EXPECT_EQ(Refusal(WriteVariant("misspelt", "neighbors: 20", "neighbours: 20")),
            "scenario " + ::testing::TempDir() +
                "/misspelt.yaml: field 'planner.neighbours': unknown field");
  EXPECT_EQ(Refusal(WriteVariant("short-m", "start: {m: [0.5]", "start: {m: [0.5, 0.1]")),
            "scenario " + ::testing::TempDir() +
                "/short-m.yaml: field 'start.m': expected 1 value(s), got 2");
  EXPECT_EQ(Refusal(WriteVariant("bad-res", "resolution: 0.01", "resolution: -0.01")),
            "scenario " + ::testing::TempDir() +
                "/bad-res.yaml: field 'map.resolution': must be positive, got -0.01");
}

// The pipe's fixed end holds it at one placement (§5.3): the origin box may be a single point,
// never a box whose max is below its min.
TEST(ScenarioTest, PipeBaseHoldsTheObjectAtTheBasesOnePlacement) {
  const Scenario s = LoadScenario(Scenarios() + "pipe-base.yaml");
  EXPECT_EQ(s.bounds.origin.min(), s.bounds.origin.max());
  EXPECT_TRUE(s.start.X_WO.translation().isApprox(s.bounds.origin.min()));
  EXPECT_TRUE(s.goal.X_WO.translation().isApprox(s.bounds.origin.min()));
  EXPECT_EQ(s.roadmap.placements_per_deformation, 1);
  EXPECT_EQ(Refusal(WriteVariant("origin-inverted", "origin: {min: [-0.3, -0.25, 0.0]",
                                 "origin: {min: [-0.3, 0.3, 0.0]")),
            "scenario " + ::testing::TempDir() +
                "/origin-inverted.yaml: field 'placements.origin.max': a max is below its min");
}

// deformctl plan-offline on a scenario whose start or goal is refused: its own message, exit 1.
int RunPlanOffline(const std::string& scenario, std::string* err) {
  const std::string out = ::testing::TempDir() + "/plan-offline.err";
  const std::string cmd = std::string(DEFORMCTL) + " plan-offline --scenario " + scenario + " 2> " +
                          out + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  *err = text.str();
  return WEXITSTATUS(status);
}

TEST(ScenarioTest, PlanOfflineRefusesBadStartsAndGoalsWithTheirOwnMessage) {
  Library(LoadScenario(Scenarios() + "plate-u-hole.yaml"));  // the cache the command reuses.
  std::string err;
  EXPECT_EQ(RunPlanOffline(WriteVariant("in-wall", "start: {m: [0.5], xyz: [-0.25, -0.2, 0.1]",
                                        "start: {m: [0.5], xyz: [-0.25, -0.05, 0.1]"),
                           &err),
            1);
  EXPECT_EQ(err, "deformctl: error: start the object is in collision with the world there\n");
  EXPECT_EQ(RunPlanOffline(WriteVariant("too-bent", "goal: {m: [0.5]", "goal: {m: [0.351]"), &err),
            1);
  EXPECT_NE(err.find("deformctl: error: goal its equilibrium is beyond the elastic limit"),
            std::string::npos)
      << err;
  EXPECT_EQ(
      RunPlanOffline(WriteVariant("out-of-range", "goal: {m: [0.5]", "goal: {m: [0.7]"), &err), 1);
  EXPECT_EQ(err, "deformctl: error: goal constraint 'd' = 0.7 m is beyond its range [0.35, 0.5]\n");
  EXPECT_EQ(RunPlanOffline(WriteVariant("misspelt2", "walk_steps: 20", "walk_stepz: 20"), &err), 1);
  EXPECT_NE(err.find("field 'planner.walk_stepz': unknown field"), std::string::npos) << err;
}

}  // namespace
}  // namespace deformd::service
