#include "deformd/planner/roadmap/roadmap_planner.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/validation/path_validator.h"
#include "roadmap_fixtures.h"
#include "snap_through_model.h"
#include "u_hole_world.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;
using testing::UHoleBounds;

constexpr double kResolution = 0.01;

const DeformationLibrary& PlateLibrary() { return testing::PaperPlateLibrary(40, 8); }
BoxWorld UHoleWorld() { return testing::UHoleWorld(PlateLibrary().model(), kResolution); }
PlanQuery UHoleQuery() { return testing::UHoleQuery(300000); }

RoadmapOptions UHoleOptions() { return testing::UHoleOptions(); }

ValidationReport Validate(const PlanResult& r, const CollisionChecker& world) {
  return ValidatePath(r.path, PlateLibrary().model(), world, UHoleBounds().workspace);
}

// One solved U-hole roadmap shared by the tests that start from it.
struct Solved {
  BoxWorld world = UHoleWorld();
  RoadmapPlanner planner{PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 7};
  PlanResult result = planner.Plan(UHoleQuery(), world);
};
Solved& SolvedUHole() {
  static Solved* solved = new Solved;
  return *solved;
}

TEST(RoadmapPlannerTest, BendsThePlateThroughTheUHoleAndThePathValidates) {
  const Solved& s = SolvedUHole();
  ASSERT_TRUE(s.result.solved()) << s.result.message;
  const ValidationReport report = Validate(s.result, s.world);
  EXPECT_TRUE(report.valid) << report.reason;
  EXPECT_GT(report.equilibria_solved, 0u);
  // It had to bend: more than the flat start deformation on the path, and below d = 0.42 m
  // somewhere (the hole's band fits the profile of d = 0.38 m).
  EXPECT_GT(s.result.stats.distinct_deformations, 1);
  double smallest_d = 1.0;
  for (const auto& seg : s.result.path.segments) {
    for (const auto& st : seg.states) smallest_d = std::min(smallest_d, st.m[0]);
  }
  EXPECT_LT(smallest_d, 0.42);
  EXPECT_TRUE(s.result.path.front().X_WO.isApprox(UHoleQuery().start_X_WO));
  EXPECT_TRUE(s.result.path.back().X_WO.isApprox(UHoleQuery().goal_X_WO));
}

// Counts of a roadmap's nodes by state: unchecked, blocked (the rest are free).
std::pair<std::size_t, std::size_t> UncheckedAndBlocked(const RoadmapPlanner& planner) {
  std::size_t unchecked = 0, blocked = 0;
  for (const auto& n : planner.nodes()) {
    unchecked += n.state == RoadmapPlanner::CheckState::kUnchecked;
    blocked += n.state == RoadmapPlanner::CheckState::kBlocked;
  }
  return {unchecked, blocked};
}

TEST(RoadmapPlannerTest, ChecksPlacementsAsGrowthAddsThemWhereMostAreBlocked) {
  // The U-hole's rooms are small beside the plate: most node checks find their placement
  // blocked, so growth checks the placements it adds while that holds. Left lazy, about half the
  // nodes of this plan stay unchecked; checked as added, under a third.
  const Solved& s = SolvedUHole();
  ASSERT_TRUE(s.result.solved()) << s.result.message;
  const auto [unchecked, blocked] = UncheckedAndBlocked(s.planner);
  const std::size_t total = s.planner.nodes().size();
  EXPECT_LT(3 * unchecked, total) << unchecked << " of " << total << " nodes unchecked, " << blocked
                                  << " blocked";
}

TEST(RoadmapPlannerTest, LeavesPlacementsUncheckedWhereMostAreFree) {
  // Two wide halves of a room and a doorway: most placements are free, so growth leaves its
  // placements to the search and most nodes are never checked.
  const BoxWorld world(testing::DoorwayWalls(), kResolution);
  RoadmapPlanner planner(PlateLibrary(), testing::DoorwayBounds(), testing::DoorwayOptions(),
                         kResolution, 7);
  const PlanResult r = planner.Plan(testing::ThroughTheDoorway(), world);
  ASSERT_TRUE(r.solved()) << r.message;
  const auto [unchecked, blocked] = UncheckedAndBlocked(planner);
  const std::size_t total = planner.nodes().size();
  EXPECT_GT(2 * unchecked, total) << unchecked << " of " << total << " nodes unchecked, " << blocked
                                  << " blocked";
}

TEST(RoadmapPlannerTest, HeldRigidAtTheStartDeformationFindsNoPathWithTheSameBudget) {
  const BoxWorld world = UHoleWorld();
  RoadmapOptions rigid = UHoleOptions();
  rigid.rigid = true;
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), rigid, kResolution, 7);
  PlanQuery q = UHoleQuery();
  q.budget.max_collision_checks = SolvedUHole().result.stats.collision_checks * 2;
  q.budget.max_new_nodes = q.budget.max_nodes;  // the checks are the budget compared.
  q.budget.max_new_edges = std::numeric_limits<std::size_t>::max();
  const PlanResult result = planner.Plan(q, world);
  EXPECT_EQ(result.status, PlanStatus::kNoPath) << result.message;
  EXPECT_GE(result.stats.collision_checks, q.budget.max_collision_checks);
  for (const auto& n : planner.nodes())
    EXPECT_EQ(n.deformation, planner.nodes().front().deformation);
}

TEST(RoadmapPlannerTest, SameSeedSameAnswer) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner again(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 7);
  const PlanResult r = again.Plan(UHoleQuery(), world);
  const PlanResult& first = SolvedUHole().result;
  ASSERT_TRUE(r.solved());
  EXPECT_EQ(r.stats.nodes, first.stats.nodes);
  EXPECT_EQ(r.stats.edges, first.stats.edges);
  EXPECT_EQ(r.stats.collision_checks, first.stats.collision_checks);
  ASSERT_EQ(r.path.segments.size(), first.path.segments.size());
  EXPECT_DOUBLE_EQ(r.path.length, first.path.length);
}

// A point (W) the middle of the plate's far held edge passes halfway along the path's first rigid
// motion: the room leaves the plate space to shift away from it.
Eigen::Vector3d PointOnFirstMotion(const PlannedPath& path) {
  const ElasticModel& model = PlateLibrary().model();
  for (const auto& seg : path.segments) {
    if (seg.kind != PathSegment::Kind::kRigid) continue;
    if ((seg.states.back().X_WO.translation() - seg.states.front().X_WO.translation()).norm() <
        0.03) {
      continue;
    }
    const Pose X = InterpolatePlacement(seg.states.front().X_WO, seg.states.back().X_WO, 0.5);
    const Shape shape = model.ComputeShape(seg.states.front().x);
    Eigen::Vector3d far = shape.samples.front();
    for (const auto& q : shape.samples) {
      if (q.x() - std::abs(q.y()) > far.x() - std::abs(far.y())) far = q;
    }
    // The obstacle goes across the path, not onto the query's start or goal.
    const Eigen::Vector3d p = X * far;
    const BoxWorld obstacle(
        {Box3(p - Eigen::Vector3d::Constant(0.01), p + Eigen::Vector3d::Constant(0.01))},
        kResolution);
    const bool on_an_end =
        obstacle.InCollision(0, model.ComputeShape(path.front().x), path.front().X_WO) ||
        obstacle.InCollision(0, model.ComputeShape(path.back().x), path.back().X_WO);
    if (!on_an_end) return p;
  }
  return Eigen::Vector3d::Zero();
}

TEST(RoadmapPlannerTest, AnObstacleAcrossThePathReopensOnlyWhatItTouchesAndRepairs) {
  Solved& s = SolvedUHole();
  ASSERT_TRUE(s.result.solved());
  const Eigen::Vector3d p = PointOnFirstMotion(s.result.path);
  const Box3 obstacle(p - Eigen::Vector3d::Constant(0.01), p + Eigen::Vector3d::Constant(0.01));
  ChangedRegion added;
  const BoxWorld blocked = s.world.With(obstacle, &added);
  EXPECT_FALSE(Validate(s.result, blocked).valid) << "the obstacle must lie across the old path";

  const std::size_t nodes = s.planner.num_nodes(), edges = s.planner.num_edges();
  std::vector<RoadmapPlanner::CheckState> node_before, edge_before;
  for (const auto& n : s.planner.nodes()) node_before.push_back(n.state);
  for (const auto& e : s.planner.edges()) edge_before.push_back(e.state);
  const ChangeReport report = s.planner.ApplyChange(added);
  EXPECT_FALSE(report.full_reset);
  EXPECT_GE(report.nodes_marked + report.edges_marked, 1u);
  EXPECT_LT(report.nodes_marked, nodes);
  EXPECT_LT(report.edges_marked, edges);
  // Exactly the marked items changed state; every other node and edge kept its check.
  std::size_t changed_nodes = 0, changed_edges = 0;
  const double reach = s.planner.cells().cell_size() * std::sqrt(3.0) + s.planner.check_step();
  const BoxWorld only_obstacle({obstacle}, kResolution);
  const BoxWorld near_obstacle({Box3(obstacle.min() - Eigen::Vector3d::Constant(reach),
                                     obstacle.max() + Eigen::Vector3d::Constant(reach))},
                               kResolution);
  for (std::size_t i = 0; i < nodes; ++i) {
    const auto& n = s.planner.nodes()[i];
    const auto& d = s.planner.deformations().at(n.deformation);
    const bool reopened = n.state == RoadmapPlanner::CheckState::kUnchecked &&
                          node_before[i] != RoadmapPlanner::CheckState::kUnchecked;
    changed_nodes += reopened;
    // Complete: a free node the obstacle touches is re-opened (growth leaves nodes unchecked, so a
    // search may have found some blocked: space that filled cannot free them, they stay blocked).
    // Local: a re-opened node comes within a cell of the obstacle.
    if (node_before[i] == RoadmapPlanner::CheckState::kFree &&
        only_obstacle.InCollision(0, d.shape, n.X_WO)) {
      EXPECT_TRUE(reopened) << "node " << i;
    }
    if (node_before[i] == RoadmapPlanner::CheckState::kBlocked) {
      EXPECT_EQ(n.state, RoadmapPlanner::CheckState::kBlocked) << "node " << i;
    }
    if (reopened) {
      EXPECT_TRUE(near_obstacle.InCollision(0, d.shape, n.X_WO)) << "node " << i;
    }
  }
  for (std::size_t i = 0; i < edges; ++i) {
    changed_edges += s.planner.edges()[i].state != edge_before[i];
    // Space that filled cannot free what was blocked: only free items are re-opened.
    if (s.planner.edges()[i].state != edge_before[i]) {
      EXPECT_EQ(edge_before[i], RoadmapPlanner::CheckState::kFree) << "edge " << i;
    }
  }
  for (std::size_t i = 0; i < nodes; ++i) {
    if (s.planner.nodes()[i].state != node_before[i]) {
      EXPECT_EQ(node_before[i], RoadmapPlanner::CheckState::kFree) << "node " << i;
    }
  }
  EXPECT_EQ(changed_nodes, report.nodes_marked);
  EXPECT_EQ(changed_edges, report.edges_marked);
  // What the obstacle re-opens is a small part of the roadmap: the items near it.
  EXPECT_LT(report.nodes_marked + report.edges_marked, (nodes + edges) / 10);

  PlanQuery repair = UHoleQuery();
  repair.budget.max_collision_checks = 100000;
  const PlanResult repaired = s.planner.Plan(repair, blocked);
  ASSERT_TRUE(repaired.solved()) << repaired.message;
  const ValidationReport v = Validate(repaired, blocked);
  EXPECT_TRUE(v.valid) << v.reason;

  ChangedRegion removed;
  const BoxWorld clear = blocked.Without(blocked.boxes().size() - 1, &removed);
  std::vector<RoadmapPlanner::CheckState> repaired_nodes, repaired_edges;
  for (const auto& n : s.planner.nodes()) repaired_nodes.push_back(n.state);
  for (const auto& e : s.planner.edges()) repaired_edges.push_back(e.state);
  const ChangeReport back = s.planner.ApplyChange(removed);
  EXPECT_FALSE(back.full_reset);
  // Space that emptied cannot block what was free: only blocked items are re-opened (the repair
  // blocked some against the obstacle, so there are some).
  std::size_t reopened = 0;
  for (std::size_t i = 0; i < repaired_nodes.size(); ++i) {
    if (s.planner.nodes()[i].state == repaired_nodes[i]) continue;
    ++reopened;
    EXPECT_EQ(repaired_nodes[i], RoadmapPlanner::CheckState::kBlocked) << "node " << i;
  }
  for (std::size_t i = 0; i < repaired_edges.size(); ++i) {
    if (s.planner.edges()[i].state == repaired_edges[i]) continue;
    ++reopened;
    EXPECT_EQ(repaired_edges[i], RoadmapPlanner::CheckState::kBlocked) << "edge " << i;
  }
  EXPECT_EQ(reopened, back.nodes_marked + back.edges_marked);
  EXPECT_GE(reopened, 1u);
  const PlanResult again = s.planner.Plan(repair, clear);
  ASSERT_TRUE(again.solved()) << again.message;
  EXPECT_TRUE(Validate(again, clear).valid);
}

// Given the new map's checker, ApplyChange decides free items an obstacle now meets (blocked, or
// still free) and re-checks re-opened blocked nodes instead of re-opening them: every state it
// leaves is what a check from scratch on the new map says, and the repaired queries solve.
TEST(RoadmapPlannerTest, ApplyChangeWithTheNewMapsCheckerDecidesWhatAChangeTouchesExactly) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 7);
  const PlanResult first = planner.Plan(UHoleQuery(), world);
  ASSERT_TRUE(first.solved()) << first.message;
  const Eigen::Vector3d p = PointOnFirstMotion(first.path);
  const Box3 obstacle(p - Eigen::Vector3d::Constant(0.01), p + Eigen::Vector3d::Constant(0.01));
  ChangedRegion added;
  const BoxWorld blocked = world.With(obstacle, &added);
  ASSERT_FALSE(Validate(first, blocked).valid) << "the obstacle must lie across the old path";
  auto expect_exact = [&](const CollisionChecker& now, const char* when) {
    std::size_t compared = 0;
    for (std::uint32_t n = 0; n < planner.num_nodes(); ++n) {
      if (planner.nodes()[n].state == RoadmapPlanner::CheckState::kUnchecked) continue;
      ++compared;
      EXPECT_EQ(planner.nodes()[n].state, planner.CheckFromScratch(false, n, now))
          << when << ": node " << n;
    }
    for (std::uint32_t e = 0; e < planner.num_edges(); ++e) {
      if (planner.edges()[e].state == RoadmapPlanner::CheckState::kUnchecked) continue;
      ++compared;
      EXPECT_EQ(planner.edges()[e].state, planner.CheckFromScratch(true, e, now))
          << when << ": edge " << e;
    }
    EXPECT_GT(compared, 0u) << when;
  };
  // A checker of another map version is refused, and the roadmap is left as it was.
  ChangedRegion stale = added;
  stale.to_version = added.to_version + 1;
  try {
    planner.ApplyChange(stale, blocked);
    ADD_FAILURE() << "a checker of another version was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "the checker answers for map version 2, the change leads to version 3");
  }
  EXPECT_EQ(planner.map_version(), world.version());

  const ChangeReport report = planner.ApplyChange(added, blocked);
  EXPECT_FALSE(report.full_reset);
  // Filled space re-opens nothing that was free: the obstacle's items are decided now.
  EXPECT_EQ(report.nodes_marked + report.edges_marked, 0u);
  EXPECT_GE(report.nodes_resolved + report.edges_resolved, 1u);
  EXPECT_GE(report.checks, report.nodes_resolved + report.edges_resolved);
  EXPECT_EQ(planner.map_version(), blocked.version());
  expect_exact(blocked, "after the obstacle came");
  PlanQuery repair = UHoleQuery();
  repair.budget.max_collision_checks = 100000;
  const PlanResult repaired = planner.Plan(repair, blocked);
  ASSERT_TRUE(repaired.solved()) << repaired.message;
  EXPECT_TRUE(Validate(repaired, blocked).valid);

  ChangedRegion removed;
  const BoxWorld clear = blocked.Without(blocked.boxes().size() - 1, &removed);
  const ChangeReport back = planner.ApplyChange(removed, clear);
  EXPECT_FALSE(back.full_reset);
  // The items the obstacle blocked are blocked by it alone: re-opened nodes are checked again
  // (free now), edges whose last colliding configuration is free now stay re-opened.
  EXPECT_EQ(back.nodes_marked, 0u);
  EXPECT_GE(back.nodes_resolved + back.edges_marked, 1u);
  expect_exact(clear, "after the obstacle went");
  const PlanResult again = planner.Plan(repair, clear);
  ASSERT_TRUE(again.solved()) << again.message;
  EXPECT_TRUE(Validate(again, clear).valid);
  expect_exact(clear, "after the query");
}

TEST(RoadmapPlannerTest, TheSameQueryAgainReusesWhatTheFirstAdded) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 7);
  const PlanResult first = planner.Plan(UHoleQuery(), world);
  ASSERT_TRUE(first.solved()) << first.message;
  const std::size_t nodes = planner.num_nodes(), edges = planner.num_edges();
  const std::size_t deformations = planner.deformations().size();
  const PlanResult again = planner.Plan(UHoleQuery(), world);
  ASSERT_TRUE(again.solved()) << again.message;
  EXPECT_EQ(planner.num_nodes(), nodes);
  EXPECT_EQ(planner.num_edges(), edges);
  EXPECT_EQ(planner.deformations().size(), deformations);
  EXPECT_EQ(again.stats.growth_rounds, 0u);
  // Only the query's own ends are checked again; the path comes from the cached checks.
  EXPECT_LE(again.stats.collision_checks, 2u);
  EXPECT_EQ(again.path.segments.size(), first.path.segments.size());
  EXPECT_DOUBLE_EQ(again.path.length, first.path.length);
  EXPECT_TRUE(Validate(again, world).valid);
}

TEST(RoadmapPlannerTest, APassedDeadlineStopsEveryStage) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 7);
  PlanQuery q = UHoleQuery();
  q.budget.deadline = std::chrono::steady_clock::now();
  const PlanResult r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kNoPath) << r.message;
  // The ends' placements are checked (and the start's equilibrium solved), then nothing: no join
  // walked, no edge checked, no growth.
  EXPECT_EQ(r.stats.growth_rounds, 0u);
  EXPECT_EQ(r.stats.edges_checked, 0u);
  EXPECT_LE(r.stats.collision_checks,
            2u + 2u * static_cast<std::size_t>(UHoleOptions().query_connections));
  for (std::uint32_t p = static_cast<std::uint32_t>(PlateLibrary().num_edges());
       p < planner.deformations().num_paths(); ++p) {
    EXPECT_FALSE(planner.deformations().path(p).prepared) << "join " << p << " was walked";
  }
}

TEST(RoadmapPlannerTest, RefusesQueriesWithTheReason) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 3);
  PlanQuery q = UHoleQuery();
  q.start_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.25, -0.1, 0.1), Eigen::Vector3d::Zero());
  PlanResult r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(r.refusal, EndRefusal::kInCollision);
  EXPECT_EQ(r.message, "start the object is in collision with the world there");

  q = UHoleQuery();
  q.goal_m[0] = 0.351;
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.refusal, EndRefusal::kBeyondElasticLimit);
  EXPECT_NE(r.message.find("goal its equilibrium is beyond the elastic limit"), std::string::npos)
      << r.message;

  q = UHoleQuery();
  q.start_m[0] = 0.6;
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(r.refusal, EndRefusal::kOutOfRange);
  EXPECT_EQ(r.message, "start constraint 'd' = 0.6 m is beyond its range [0.35, 0.5]");

  q = UHoleQuery();
  q.goal_X_WO.translation().z() = 0.15;  // the flat plate is fine there, but 0.5 m long...
  q.goal_X_WO.translation().x() = 0.0;   // ...its far edge leaves the 0.35 m workspace.
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.refusal, EndRefusal::kOutsideWorkspace);
  EXPECT_EQ(r.message, "goal the object leaves the workspace bounds there");

  q = UHoleQuery();
  q.start_m.resize(2);
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(r.refusal, EndRefusal::kWrongSize);
  EXPECT_EQ(r.message, "start has 2 constraint values; the bezier_plate takes 1");

  q = UHoleQuery();
  q.goal_X_WO.translation().y() = std::numeric_limits<double>::quiet_NaN();
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.refusal, EndRefusal::kNonFinitePose);
  EXPECT_EQ(r.message, "goal the object pose is not finite");

  q = UHoleQuery();  // accepted ends: no refusal, whatever the search then finds.
  q.budget.deadline = std::chrono::steady_clock::now();
  r = planner.Plan(q, world);
  EXPECT_EQ(r.status, PlanStatus::kNoPath) << r.message;
  EXPECT_EQ(r.refusal, EndRefusal::kNone) << r.message;
}

TEST(RoadmapPlannerTest, RefusesAnUnstableStartWithItsOwnMessage) {
  // Below m = 0.5 the straight state of this model is an equilibrium but not a minimum: the
  // library keeps only m > 0.5, and a start at m = 0.4 solved warm from the nearest (straight)
  // deformation lands on the unstable straight state.
  auto model = std::make_shared<const testing::SnapThroughModel>();
  LibraryBuildOptions options;
  options.samples = 8;
  options.neighbors = 2;
  const DeformationLibrary library = BuildLibrary(model, options);
  ASSERT_GT(library.num_deformations(), 0u);
  for (const Deformation& d : library.deformations()) ASSERT_GT(d.m[0], 0.5);
  PlacementBounds bounds;
  bounds.workspace = Box3(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  bounds.origin = Box3(Eigen::Vector3d(-0.5, -0.5, -0.5), Eigen::Vector3d(0.5, 0.5, 0.5));
  const BoxWorld empty({}, kResolution);
  RoadmapPlanner planner(library, bounds, RoadmapOptions{}, kResolution, 1);
  PlanQuery q;
  q.start_m = Eigen::VectorXd::Constant(1, 0.4);
  q.goal_m = Eigen::VectorXd::Constant(1, 0.8);
  q.goal_X_WO.translation().x() = 0.2;
  PlanResult r = planner.Plan(q, empty);
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_EQ(r.refusal, EndRefusal::kUnstable);
  EXPECT_EQ(r.message, "start its equilibrium is unstable (the Hessian is not positive definite)");
  std::swap(q.start_m, q.goal_m);
  r = planner.Plan(q, empty);
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_EQ(r.refusal, EndRefusal::kUnstable);
  EXPECT_EQ(r.message, "goal its equilibrium is unstable (the Hessian is not positive definite)");
}

TEST(RoadmapPlannerTest, SavedRoadmapLoadsAndAnswersTheSame) {
  Solved& s = SolvedUHole();
  const std::string path = ::testing::TempDir() + "/u_hole.roadmap";
  s.planner.Save(path);
  auto loaded = RoadmapPlanner::Load(path, PlateLibrary(), UHoleBounds(), UHoleOptions());
  EXPECT_EQ(loaded->num_nodes(), s.planner.num_nodes());
  EXPECT_EQ(loaded->num_edges(), s.planner.num_edges());
  EXPECT_EQ(loaded->map_version(), s.planner.map_version());
  const BoxWorld& world = s.world;
  const BoxWorld same(world.boxes(), kResolution, s.planner.map_version());
  const PlanResult a = loaded->Plan(UHoleQuery(), same);
  const PlanResult b = s.planner.Plan(UHoleQuery(), same);
  ASSERT_TRUE(a.solved());
  ASSERT_TRUE(b.solved());
  EXPECT_EQ(a.stats.collision_checks, b.stats.collision_checks);
  EXPECT_DOUBLE_EQ(a.path.length, b.path.length);
  // The loaded roadmap's free edges name library deformation paths this process never walked:
  // its path must still carry every state, time the same, and pass the validator.
  ASSERT_EQ(a.path.segments.size(), b.path.segments.size());
  for (std::size_t i = 0; i < a.path.segments.size(); ++i) {
    EXPECT_EQ(a.path.segments[i].states.size(), b.path.segments[i].states.size())
        << "segment " << i;
  }
  MotionLimits limits;
  limits.m_velocity = Eigen::VectorXd::Constant(1, 0.05);
  limits.m_acceleration = Eigen::VectorXd::Constant(1, 0.1);
  EXPECT_DOUBLE_EQ(PathDuration(a.path, limits), PathDuration(b.path, limits));
  for (const PathSegment& seg : a.path.segments) EXPECT_GE(seg.states.size(), 2u);
  const ValidationReport report = Validate(a, same);
  EXPECT_TRUE(report.valid) << report.reason;

  // A flipped byte is refused by the checksum, a cut file as truncated.
  std::string bytes = ReadWholeFile(path);
  bytes[bytes.size() / 2] ^= 0x40;
  WriteFileAtomically(path + ".bad", bytes);
  try {
    RoadmapPlanner::Load(path + ".bad", PlateLibrary(), UHoleBounds(), UHoleOptions());
    FAIL() << "a corrupt roadmap loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt (checksum mismatch)"), std::string::npos)
        << e.what();
  }
  WriteFileAtomically(path + ".cut", ReadWholeFile(path).substr(0, 100));
  try {
    RoadmapPlanner::Load(path + ".cut", PlateLibrary(), UHoleBounds(), UHoleOptions());
    FAIL() << "a truncated roadmap loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST(RoadmapPlannerTest, TrajectoryKeepsTheLimitsAndTheGraspFrames) {
  const Solved& s = SolvedUHole();
  ASSERT_TRUE(s.result.solved());
  MotionLimits limits;
  limits.m_velocity = Eigen::VectorXd::Constant(1, 0.05);
  limits.m_acceleration = Eigen::VectorXd::Constant(1, 0.1);
  const ElasticModel& model = PlateLibrary().model();
  const auto samples = TimeParameterize(s.result.path, model, limits, 100.0, true);
  ASSERT_GT(samples.size(), 2u);
  EXPECT_NEAR(samples.back().t, PathDuration(s.result.path, limits), 1e-9);
  EXPECT_TRUE(samples.front().X_WO.isApprox(s.result.path.front().X_WO));
  EXPECT_TRUE(samples.back().X_WO.isApprox(s.result.path.back().X_WO));
  for (std::size_t i = 1; i < samples.size(); ++i) {
    const double dt = samples[i].t - samples[i - 1].t;
    ASSERT_GT(dt, 0.0);
    EXPECT_LE(std::abs(samples[i].m[0] - samples[i - 1].m[0]) / dt, 0.05 * 1.0001);
    const Eigen::Vector3d v =
        (samples[i].X_WO.translation() - samples[i - 1].X_WO.translation()) / dt;
    for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(v[k]), limits.placement_velocity[k] * 1.0001);
    const GraspFrames g = model.ComputeGraspFrames(samples[i].m);
    EXPECT_TRUE(samples[i].X_WA2.isApprox(samples[i].X_WO * g.X_OA2));
    EXPECT_TRUE(samples[i].X_WA1.isApprox(samples[i].X_WO * g.X_OA1));
    EXPECT_EQ(samples[i].p_WS.size(),
              s.result.path.front().x.size() > 0
                  ? model.ComputeShape(s.result.path.front().x).samples.size()
                  : 0u);
  }
  MotionLimits bad = limits;
  bad.m_velocity[0] = 0.0;
  EXPECT_THROW(TimeParameterize(s.result.path, model, bad, 100.0, false), std::invalid_argument);
}

}  // namespace
}  // namespace deformd::planner
