// A workspace roadmap of ship-box (grown with no map) on a map it has never seen, part of whose
// workspace the map does not know: applied as a change from the empty map, every state that
// stands is what a check from scratch in the new map says, unknown space counted as an obstacle,
// and the plan keeps its clearance from that space.
#include "deformd/planner/roadmap/workspace_roadmap.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <memory>
#include <optional>
#include <string>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/obstacle_region.h"
#include "deformd/perception/scene.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

using State = planner::RoadmapPlanner::CheckState;

// The map below knows the space around the workspace up to y = 0.095, so the voxels up to y = 0.10
// (m, W): beyond, it knows nothing.
constexpr double kKnownBoxMaxY = 0.095;
constexpr double kUnknownFromY = 0.10;

const Scenario& ShipBox() {
  static const Scenario* s = [] {
    setenv("DEFORMD_CACHE_DIR", DEFORMD_TEST_CACHE_DIR, 1);
    auto* scenario =
        new Scenario(LoadScenario(DEFORMD_SOURCE_DIR "/deploy/scenarios/ship-box.yaml"));
    // Start and goal 2 cm towards -y, so that the plate (0.2 m wide) stays clear of y > 0.10.
    scenario->start.X_WO.translation().y() = -0.02;
    scenario->goal.X_WO.translation().y() = -0.02;
    return scenario;
  }();
  return *s;
}

const ScenarioLibrary& Library() {
  static const ScenarioLibrary* lib = new ScenarioLibrary(ObtainLibrary(ShipBox(), std::nullopt));
  return *lib;
}

// Ship-box's obstacles, the space around the workspace known only up to y = kKnownBoxMaxY.
std::shared_ptr<const perception::WorldSnapshot> PartlyKnownWorld() {
  const Scenario& s = ShipBox();
  const perception::SnapshotOptions options =
      ClearanceOptions(s.clearance, /*unknown_is_occupied=*/true, s.roadmap.check_step);
  planner::Box3 known = s.bounds.workspace;
  known.min().array() -= 0.03;
  known.max().array() += 0.03;
  known.max().y() = kKnownBoxMaxY;
  return perception::WorldSnapshot::Build(
      perception::RasteriseScene(s.obstacles, s.resolution, known), {}, options, nullptr);
}

TEST(WorkspaceRoadmapOnAMap, UnknownSpaceReopensWhatItMayBlockAndThePlanAvoidsIt) {
  const Scenario& s = ShipBox();
  const ScenarioLibrary& lib = Library();
  planner::RoadmapPlanner roadmap(*lib.library, s.bounds, s.roadmap, s.resolution, s.seed);
  planner::WorkspaceGrowth growth;
  growth.target_nodes = 400;
  const planner::WorkspaceGrowthSummary grown = planner::GrowWorkspaceRoadmap(roadmap, growth);
  ASSERT_GE(grown.free_nodes, 400u);

  const auto world = PartlyKnownWorld();
  ASSERT_TRUE(world->unknown_is_occupied());
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  // The change names the unknown part of the workspace.
  planner::Box3 within = s.bounds.workspace;
  const planner::ChangedRegion change =
      perception::ChangeFromEmptyWorld(*world, within, roadmap.map_version());
  bool unknown_named = false;
  for (const planner::Box3& b : change.filled) {
    unknown_named |= b.contains(Eigen::Vector3d(0.0, 0.12, 0.2));
  }
  EXPECT_TRUE(unknown_named);

  const planner::ChangeReport report = ApplyToWorkspaceRoadmap(roadmap, *world);
  EXPECT_FALSE(report.full_reset);
  EXPECT_GT(report.nodes_marked, 0u);
  std::size_t standing = 0;
  for (std::uint32_t n = 0; n < roadmap.num_nodes(); ++n) {
    const State state = roadmap.nodes()[n].state;
    if (state == State::kUnchecked) continue;
    ++standing;
    ASSERT_EQ(state, roadmap.CheckFromScratch(false, n, checker)) << "node " << n;
  }
  for (std::uint32_t e = 0; e < roadmap.num_edges(); ++e) {
    const State state = roadmap.edges()[e].state;
    if (state == State::kUnchecked) continue;
    ++standing;
    ASSERT_EQ(state, roadmap.CheckFromScratch(true, e, checker)) << "edge " << e;
  }

  EXPECT_GT(standing, 0u) << "the change re-opened everything";
  const planner::PlanResult result = roadmap.Plan(ScenarioQuery(s), checker);
  ASSERT_TRUE(result.solved()) << result.message;
  const planner::ValidationReport valid =
      planner::ValidatePath(result.path, lib.library->model(), checker, s.bounds.workspace);
  EXPECT_TRUE(valid.valid) << valid.reason;
  // Every surface point of every state keeps the clearance from the unknown space.
  const double clearance = world->clearance();
  for (const planner::PathSegment& segment : result.path.segments) {
    for (const planner::PathState& state : segment.states) {
      const planner::Shape shape = lib.library->model().ComputeShape(state.x);
      for (const Eigen::Vector3d& p : shape.samples) {
        ASSERT_LE((state.X_WO * p).y(), kUnknownFromY - clearance);
      }
    }
  }

  // The scenario's own ends (y = 0) reach into the unknown space: refused as such.
  planner::PlanQuery into = ScenarioQuery(s);
  into.start_X_WO.translation().y() = 0.0;
  const planner::PlanResult refused = roadmap.Plan(into, checker);
  EXPECT_EQ(refused.status, planner::PlanStatus::kInvalidStart) << refused.message;
  EXPECT_EQ(refused.refusal, planner::EndRefusal::kInUnknownSpace) << refused.message;
}

}  // namespace
}  // namespace deformd::service
