// The independent validator refusing crafted bad paths, one per check, each naming its reason:
// a one-coordinate buckling model (two equilibrium branches below m_c, an unstable straight
// state, an elastic limit) placed in voxel worlds built by perception (occupied and unknown
// space, measured clearance).
#include "deformd/planner/validation/path_validator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "../roadmap/snap_through_model.h"
#include "deformd/perception/collision_checker.h"
#include "deformd/perception/scene.h"
#include "deformd/perception/world_snapshot.h"
#include "deformd/planner/roadmap/placement.h"

namespace deformd::planner {
namespace {

// SnapThroughModel with a curvature limit its lower branch crosses: |q| <= 0.35, so the buckled
// equilibria q = ±sqrt(0.5 - m) are admissible for m >= 0.3775 only.
class LimitedSnapThrough : public testing::SnapThroughModel {
 public:
  StrainReport Strains(const Eigen::VectorXd& x) const override {
    StrainReport r = SnapThroughModel::Strains(x);
    r.curvature_limit = 0.35;
    return r;
  }
};

constexpr double kResolution = 0.01;

Eigen::VectorXd M(double m) { return Eigen::VectorXd::Constant(1, m); }
Eigen::VectorXd X(double m, double q) { return Eigen::Vector2d(m, q); }
// The buckled equilibrium on the upper (+1) or lower (-1) branch, m < m_c.
double Q(double m, int branch) {
  return branch * std::sqrt(testing::SnapThroughModel::kCritical - m);
}

Pose At(double x, double y, double z) {
  return PoseFromXyzRpy(Eigen::Vector3d(x, y, z), Eigen::Vector3d::Zero());
}

PathState State(double m, double q, const Pose& X_WO) { return {M(m), X(m, q), X_WO}; }

PathSegment Rigid(const PathState& from, const Pose& to) {
  PathSegment s;
  s.kind = PathSegment::Kind::kRigid;
  s.states = {from, {from.m, from.x, to}};
  return s;
}

// A deformation segment along m at one placement, its states on `branch`.
PathSegment Deform(double m0, double m1, int branch, const Pose& X_WO, int steps = 10) {
  PathSegment s;
  s.kind = PathSegment::Kind::kDeformation;
  for (int i = 0; i <= steps; ++i) {
    const double m = m0 + (m1 - m0) * i / steps;
    s.states.push_back(State(m, Q(m, branch), X_WO));
  }
  return s;
}

// A wall of occupied voxels: the box x in [0.4, 0.5], everything around it known free within
// `known` (empty: the whole workspace), unknown beyond it.
struct World {
  explicit World(bool unknown_is_occupied = false, Box3 known = Box3()) {
    perception::Scene scene;
    perception::BoxObstacle wall;
    wall.size = Eigen::Vector3d(0.1, 0.4, 0.4);
    wall.X_WB = At(0.45, 0.0, 0.2);
    scene.boxes.push_back(wall);
    if (known.isEmpty()) known = workspace;
    perception::SnapshotOptions options;
    options.unknown_is_occupied = unknown_is_occupied;
    snapshot = perception::WorldSnapshot::Build(
        perception::RasteriseScene(scene, kResolution, known), {}, options, nullptr);
    checker = std::make_unique<perception::WorldCollisionChecker>(
        snapshot, std::make_shared<perception::ShapeBvhCache>());
  }
  Box3 workspace{Eigen::Vector3d(-0.2, -0.3, -0.1), Eigen::Vector3d(0.8, 0.3, 0.5)};
  std::shared_ptr<const perception::WorldSnapshot> snapshot;
  std::unique_ptr<perception::WorldCollisionChecker> checker;
};

// Buckled up at m = 0.45 at the origin, slid 0.2 m along x, then bent further to m = 0.4 on the
// same branch: 0.2 m short of the wall (x = 0.4) at its nearest.
PlannedPath GoodPath() {
  PlannedPath p;
  const Pose A = At(0.0, 0.0, 0.2), B = At(0.2, 0.0, 0.2);
  p.segments.push_back(Rigid(State(0.45, Q(0.45, +1), A), B));
  p.segments.push_back(Deform(0.45, 0.40, +1, B));
  return p;
}

class PathValidator : public ::testing::Test {
 protected:
  ValidationReport Validate(const PlannedPath& p, const World& w, ValidationOptions o = {}) {
    return ValidatePath(p, model_, *w.checker, w.workspace, o);
  }
  void ExpectRefused(const ValidationReport& r, ValidationCheck check, const std::string& words) {
    EXPECT_FALSE(r.valid);
    EXPECT_EQ(r.failed, check) << ToString(r.failed) << ": " << r.reason;
    EXPECT_NE(r.reason.find(words), std::string::npos) << r.reason;
  }
  LimitedSnapThrough model_;
};

TEST_F(PathValidator, AcceptsAGoodPathAndMeasuresItsClearance) {
  const World w;
  const ValidationReport r = Validate(GoodPath(), w);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_EQ(r.failed, ValidationCheck::kNone);
  // The square's far edge reaches x = 0.3 at the end; the wall starts at 0.4. The search reaches
  // clearance + max_move + resolution / 2 = 0.01 m only: nothing within it, every state counts as
  // 0.01 m away, and between two of them 5 mm apart the bound is 0.01 - 0.005 / 2.
  EXPECT_NEAR(r.min_clearance_m, 0.0075, 1e-12);
  EXPECT_DOUBLE_EQ(r.clearance_m, 0.0);
}

TEST_F(PathValidator, RefusesOptionsOutOfRangeNamingThem) {
  const World w;
  auto refusal = [&](ValidationOptions o) {
    try {
      Validate(GoodPath(), w, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  ValidationOptions o;
  o.max_move = -0.001;
  EXPECT_EQ(refusal(o).rfind("validation max_move must be a distance of at least 0 m", 0), 0u);
  o = {};
  o.shape_tolerance = std::numeric_limits<double>::infinity();
  EXPECT_EQ(refusal(o).rfind("validation shape_tolerance must be", 0), 0u);
  o = {};
  o.max_halvings = -1;
  EXPECT_EQ(refusal(o), "validation max_halvings must be at least 0, got -1");
  o = {};
  o.clearance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(refusal(o).rfind("validation clearance must be a number", 0), 0u);
  EXPECT_EQ(refusal(ValidationOptions{}), "accepted");
}

TEST_F(PathValidator, MeasuresTheLeastClearanceNearAWall) {
  const World w;
  PlannedPath p;
  // Slides to 0.02 m from the wall (the square's far edge at x = 0.38).
  p.segments.push_back(Rigid(State(0.45, Q(0.45, +1), At(0.0, 0.0, 0.2)), At(0.28, 0.0, 0.2)));
  ValidationOptions o;
  o.clearance = 0.015;  // searched to 0.025 m
  const ValidationReport r = Validate(p, w, o);
  ASSERT_TRUE(r.valid) << r.reason;
  EXPECT_NEAR(r.min_clearance_m, 0.02, 1e-9);
}

TEST_F(PathValidator, RefusesClearanceBelowTheBound) {
  const World w;
  PlannedPath p;
  p.segments.push_back(Rigid(State(0.45, Q(0.45, +1), At(0.0, 0.0, 0.2)), At(0.28, 0.0, 0.2)));
  ValidationOptions o;
  o.clearance = 0.05;
  const ValidationReport r = Validate(p, w, o);
  ExpectRefused(r, ValidationCheck::kClearance, "less than the clearance of 0.05 m");
  EXPECT_EQ(r.segment, 0u);
  EXPECT_GT(r.segment_fraction, 0.0);
  EXPECT_NEAR(r.p_W_obstacle.x(), 0.405, 1e-9);  // the nearest wall voxel's centre
  EXPECT_LT(r.min_clearance_m, 0.05);
}

TEST_F(PathValidator, RefusesACollision) {
  const World w;
  PlannedPath p;
  p.segments.push_back(Rigid(State(0.45, Q(0.45, +1), At(0.0, 0.0, 0.2)), At(0.35, 0.0, 0.2)));
  ExpectRefused(Validate(p, w), ValidationCheck::kCollision, "collides with the world");
}

TEST_F(PathValidator, RefusesUnknownSpace) {
  // Known only for x < 0.25: the path slides into space nobody observed.
  const World w(/*unknown_is_occupied=*/true,
                Box3(Eigen::Vector3d(-0.2, -0.3, -0.1), Eigen::Vector3d(0.25, 0.3, 0.5)));
  PlannedPath p;
  p.segments.push_back(Rigid(State(0.45, Q(0.45, +1), At(0.0, 0.0, 0.2)), At(0.2, 0.0, 0.2)));
  const ValidationReport r = Validate(p, w);
  ExpectRefused(r, ValidationCheck::kUnknownSpace, "space the map does not know");
  EXPECT_GT(r.X_WO.translation().x(), 0.1);  // where: part way along the slide
}

TEST_F(PathValidator, RefusesLeavingTheWorkspace) {
  World w;
  w.workspace = Box3(Eigen::Vector3d(-0.2, -0.3, -0.1), Eigen::Vector3d(0.25, 0.3, 0.5));
  ExpectRefused(Validate(GoodPath(), w), ValidationCheck::kWorkspace, "leaves the workspace");
}

TEST_F(PathValidator, RefusesABranchJump) {
  const World w;
  PlannedPath p = GoodPath();
  // The slide holds the square bowed up; the deformation after it claims the lower branch
  // (bowed down): 4.5 mm apart at the far edge, more than the 2 mm tolerance asked for.
  p.segments.back() = Deform(0.45, 0.40, -1, At(0.2, 0.0, 0.2));
  ValidationOptions o;
  o.max_move = 0.002;
  ExpectRefused(Validate(p, w, o), ValidationCheck::kBranch, "another equilibrium branch");
}

TEST_F(PathValidator, RefusesADiscontinuity) {
  const World w;
  PlannedPath p = GoodPath();
  // The deformation segment starts 5 cm from where the slide ended.
  for (PathState& s : p.segments.back().states) s.X_WO = At(0.25, 0.0, 0.2);
  ExpectRefused(Validate(p, w), ValidationCheck::kContinuity,
                "does not start where the previous one ended");
}

TEST_F(PathValidator, RefusesAnUnstableState) {
  const World w;
  PlannedPath p;
  // Straight (q = 0) below m_c: an equilibrium, but a maximum along q.
  p.segments.push_back(Rigid(State(0.45, 0.0, At(0.0, 0.0, 0.2)), At(0.1, 0.0, 0.2)));
  ExpectRefused(Validate(p, w), ValidationCheck::kStability, "unstable");
}

TEST_F(PathValidator, RefusesAStateBeyondTheElasticLimit) {
  const World w;
  PlannedPath p = GoodPath();
  // Bent on to m = 0.35, where |q| = 0.387 exceeds the limit of 0.35.
  p.segments.back() = Deform(0.45, 0.35, +1, At(0.2, 0.0, 0.2));
  ExpectRefused(Validate(p, w), ValidationCheck::kElasticLimit, "beyond the elastic limit");
}

TEST_F(PathValidator, RefusesAnEmptyPath) {
  const World w;
  ExpectRefused(Validate(PlannedPath(), w), ValidationCheck::kMalformed, "empty");
}

}  // namespace
}  // namespace deformd::planner
