#include "deformd/planner/roadmap/roadmap_planner.h"

#include <gtest/gtest.h>

#include <iostream>
#include <cstdlib>
#include <memory>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/validation/path_validator.h"
#include "u_hole_world.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;

constexpr double kResolution = 0.01;

// One library for the whole test binary: building it is the slow part.
const DeformationLibrary& PlateLibrary() {
  static const DeformationLibrary* library = [] {
    LibraryBuildOptions options;
    options.samples = 40;
    options.neighbors = 8;
    options.max_step_displacement = 0.005;
    return new DeformationLibrary(BuildLibrary(MakeModel(PaperSteelPlate()), options));
  }();
  return *library;
}

std::vector<Eigen::Vector2d> BentProfile(const testing::UHoleGeometry& g) {
  const ElasticModel& model = PlateLibrary().model();
  EquilibriumSolver solver(model);
  const EquilibriumResult r = solver.SolveCold(Eigen::VectorXd::Constant(1, 0.38));
  std::vector<Eigen::Vector2d> profile;
  for (const auto& p : model.ComputeShape(r.x).samples) {
    if (std::abs(p.y()) < 1e-9) profile.emplace_back(g.foot.x() + p.x(), g.foot.y() + p.z());
  }
  return profile;
}

BoxWorld UHoleWorld() {
  const testing::UHoleGeometry g;
  return BoxWorld(testing::UHoleBoxes(BentProfile(g), g), kResolution);
}

PlacementBounds UHoleBounds() {
  PlacementBounds b;
  b.workspace = testing::UHoleGeometry{}.workspace;
  b.origin = Box3(Eigen::Vector3d(-0.3, -0.25, 0.0), Eigen::Vector3d(-0.1, 0.25, 0.12));
  return b;
}

RoadmapOptions UHoleOptions() {
  RoadmapOptions o;
  o.placements_per_deformation = std::getenv("RM_N") ? std::atoi(std::getenv("RM_N")) : 40;
  o.neighbors = std::getenv("RM_K") ? std::atoi(std::getenv("RM_K")) : 15;
  o.enhancement_nodes = std::getenv("RM_M") ? std::atoi(std::getenv("RM_M")) : 4;
  o.walk_reflections = 3;
  o.walk_steps = std::getenv("RM_W") ? std::atoi(std::getenv("RM_W")) : 30;
  return o;
}

PlanQuery UHoleQuery() {
  PlanQuery q;
  q.start_m = Eigen::VectorXd::Constant(1, 0.5);
  q.start_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.25, -0.2, 0.1), Eigen::Vector3d::Zero());
  q.goal_m = Eigen::VectorXd::Constant(1, 0.5);
  q.goal_X_WO = PoseFromXyzRpy(Eigen::Vector3d(-0.25, 0.2, 0.1), Eigen::Vector3d::Zero());
  q.budget.max_collision_checks = 300000;
  return q;
}

TEST(RoadmapPlannerTest, BendsThePlateThroughTheUHoleAndThePathValidates) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 1);
  const PlanResult result = planner.Plan(UHoleQuery(), world);
  std::cout << ToString(result.status) << " " << result.message << " nodes " << result.stats.nodes
            << " edges " << result.stats.edges << " checks " << result.stats.collision_checks
            << " rounds " << result.stats.growth_rounds << " s " << result.stats.seconds
            << " defs " << result.stats.distinct_deformations << "\n";
  ASSERT_TRUE(result.solved()) << result.message;
  const ValidationReport report =
      ValidatePath(result.path, PlateLibrary().model(), world, UHoleBounds().workspace);
  EXPECT_TRUE(report.valid) << report.reason;
  EXPECT_GT(result.stats.distinct_deformations, 1);
}

}  // namespace
}  // namespace deformd::planner
namespace deformd::planner {
namespace {
TEST(RoadmapPlannerTest, DebugPassage) {
  const BoxWorld world = UHoleWorld();
  const auto& lib = PlateLibrary();
  for (const auto& d : lib.deformations()) {
    if (d.branch != 0 || std::abs(d.m[0] - 0.38) > 0.02) continue;
    int free = 0, total = 0;
    for (double y = -0.12; y <= 0.12; y += 0.01) {
      ++total;
      free += !world.InCollision(0, d.shape, PoseFromXyzRpy(Eigen::Vector3d(-0.19, y, 0.03), Eigen::Vector3d::Zero()));
    }
    std::cout << "d " << d.m[0] << " free " << free << "/" << total << "\n";
  }
}
}  // namespace
}  // namespace deformd::planner
namespace deformd::planner {
namespace {
void Try(const char* name, double m0, Eigen::Vector3d p0, double m1, Eigen::Vector3d p1) {
  const BoxWorld world = UHoleWorld();
  RoadmapPlanner planner(PlateLibrary(), UHoleBounds(), UHoleOptions(), kResolution, 1);
  PlanQuery q = UHoleQuery();
  q.start_m[0] = m0; q.goal_m[0] = m1;
  q.start_X_WO = PoseFromXyzRpy(p0, Eigen::Vector3d::Zero());
  q.goal_X_WO = PoseFromXyzRpy(p1, Eigen::Vector3d::Zero());
  q.budget.max_collision_checks = 20000;
  const PlanResult r = planner.Plan(q, world);
  std::cout << name << ": " << ToString(r.status) << " " << r.message << " nodes " << r.stats.nodes
            << " edges " << r.stats.edges << " checks " << r.stats.collision_checks << " rounds "
            << r.stats.growth_rounds << " defs " << r.stats.distinct_deformations << " segs " << r.path.segments.size() << "\n";
  if (r.solved()) {
    auto v = ValidatePath(r.path, PlateLibrary().model(), world, UHoleBounds().workspace);
    std::cout << "  valid " << v.valid << " " << v.reason << "\n";
  }
}
TEST(RoadmapPlannerTest, DebugQueries) {
  Try("flat A->A", 0.5, {-0.25, -0.2, 0.1}, 0.5, {-0.25, -0.25, 0.05});
  Try("flat->bent A", 0.5, {-0.25, -0.2, 0.1}, 0.38, {-0.19, -0.15, 0.03});
  Try("bent through", 0.38, {-0.19, -0.15, 0.03}, 0.38, {-0.19, 0.15, 0.03});
  Try("bent A->B moved", 0.38, {-0.22, -0.2, 0.02}, 0.38, {-0.19, 0.15, 0.03});
}
}  // namespace
}  // namespace deformd::planner
