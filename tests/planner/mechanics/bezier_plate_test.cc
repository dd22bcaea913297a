// bezier_plate (paper §5.1): derivatives, rest, invariance and the pinned-pinned Euler elastica.
#include "deformd/planner/mechanics/bezier_plate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "model_checks.h"

namespace deformd::planner {
namespace {

using mechanics_test::GradientError;
using mechanics_test::HessianError;
using mechanics_test::Perturbed;

TEST(BezierPlate, AnalyticGradientAndHessianMatchFiniteDifferences) {
  const BezierPlate plate(PaperSteelPlate());
  const Eigen::VectorXd rest = plate.RestState();
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd x = Perturbed(rest, 0.02, seed);
    EXPECT_LT(GradientError(plate, x, 1e-7), 1e-6) << "seed " << seed;
    EXPECT_LT(HessianError(plate, x, 1e-7), 1e-6) << "seed " << seed;
  }
}

TEST(BezierPlate, RestStateHasZeroEnergyAndGradient) {
  const ObjectSpec spec = PaperSteelPlate();
  const BezierPlate plate(spec);
  Eigen::VectorXd gradient;
  // Zero up to rounding: |S'|² - L² of the evenly spaced control points is a few ulps of L², and
  // the membrane stiffness E·W·h turns an ulp of strain into 1e-16·E·W·h of force.
  const double axial_stiffness = spec.youngs_modulus * spec.width * spec.thickness;
  const double energy = plate.EnergyAndGradient(plate.RestState(), &gradient);
  EXPECT_LE(energy, 1e-30 * axial_stiffness * spec.length);
  EXPECT_LE(gradient.lpNorm<Eigen::Infinity>(), 1e-14 * axial_stiffness);
}

TEST(BezierPlate, EnergyIsInvariantUnderRigidMotionsOfThePlane) {
  const BezierPlate plate(PaperSteelPlate());
  const Eigen::VectorXd x = Perturbed(plate.RestState(), 0.02, 7);
  const Eigen::Rotation2Dd rotation(0.83);
  const Eigen::Vector2d translation(0.3, -1.2);
  Eigen::VectorXd moved = x;
  for (Eigen::Index p = 0; p < x.size() / 2; ++p) {
    moved.segment<2>(2 * p) = rotation * x.segment<2>(2 * p) + translation;
  }
  EXPECT_NEAR(plate.Energy(moved), plate.Energy(x), 1e-10 * plate.Energy(x));
}

// The held edges are pinned (free tangents): the first-mode pinned-pinned elastica. The paper's
// 10 control points (degree 9) meet the bounds down to d = 0.7 L; at d = 0.5 L they stay 0.9 % high
// in energy and 1.4 % low in deflection (the degree cannot follow the elastica's turning tangent at
// near-constant speed), so that case uses 12 points, which the object file allows.
struct ElasticaCase {
  double d_over_L;
  int control_points;
};

class BezierElastica : public ::testing::TestWithParam<ElasticaCase> {};

TEST_P(BezierElastica, MatchesThePinnedPinnedEulerElastica) {
  ObjectSpec spec = PaperSteelPlate();
  spec.control_points = GetParam().control_points;
  const BezierPlate plate(spec);
  EquilibriumSolver solver(plate);
  const double L = spec.length;
  const Eigen::VectorXd m = Eigen::VectorXd::Constant(1, GetParam().d_over_L * L);
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const mechanics_test::Elastica elastica = mechanics_test::SolveElastica(GetParam().d_over_L);
  const double B = spec.youngs_modulus * spec.width * std::pow(spec.thickness, 3) /
                   (12.0 * (1.0 - spec.poisson_ratio * spec.poisson_ratio));
  const double energy = elastica.PinnedEnergy(B, L);
  const double deflection = elastica.PinnedDeflection(L);
  EXPECT_NEAR(result.energy, energy, 0.005 * energy);
  EXPECT_NEAR(plate.ProfilePoint(result.x, 0.5).y(), deflection, 0.01 * deflection);
}

INSTANTIATE_TEST_SUITE_P(EndsPushedTo, BezierElastica,
                         ::testing::Values(ElasticaCase{0.9, 10}, ElasticaCase{0.7, 10},
                                           ElasticaCase{0.5, 12}));

TEST(BezierPlate, StartTableLeadsToTheElasticaStartsEquilibriaInFewerNewtonSteps) {
  const BezierPlate tabled(PaperSteelPlate());
  // The same plate with a constraint range above 0.99 L has no table: the elastica start.
  ObjectSpec spec = PaperSteelPlate();
  spec.constraints.front().min = 0.496;
  const BezierPlate untabled(spec);
  EXPECT_EQ(tabled.start_table_nodes(), 48);
  EXPECT_EQ(untabled.start_table_nodes(), 0);
  EquilibriumSolver with_table(tabled), without_table(untabled);
  for (double d : {0.351, 0.3777, 0.41, 0.4433, 0.47, 0.494}) {
    const Eigen::VectorXd m = Eigen::VectorXd::Constant(1, d);
    for (int branch = 0; branch < 2; ++branch) {
      const EquilibriumResult a = with_table.Solve(m, tabled.BranchInitialGuess(m, branch));
      const EquilibriumResult b = without_table.Solve(m, untabled.BranchInitialGuess(m, branch));
      ASSERT_TRUE(a.converged() && b.converged()) << "d = " << d;
      EXPECT_NEAR(a.energy, b.energy, 1e-9 * b.energy) << "d = " << d << ", branch " << branch;
      EXPECT_EQ(a.stable, b.stable) << "d = " << d;
      EXPECT_EQ(a.admissible(), b.admissible()) << "d = " << d;
      EXPECT_NEAR(tabled.ProfilePoint(a.x, 0.5).y(), untabled.ProfilePoint(b.x, 0.5).y(), 1e-9)
          << "d = " << d << ", branch " << branch;
      EXPECT_LE(a.iterations, 2) << "d = " << d;
      EXPECT_LT(a.iterations, b.iterations) << "d = " << d;
    }
  }
}

TEST(BezierPlate, ShapeHasTheSameSamplesForEveryStateAndSpansTheWidth) {
  const ObjectSpec spec = PaperSteelPlate();
  const BezierPlate plate(spec);
  const Shape rest = plate.ComputeShape(plate.RestState());
  const Shape bent = plate.ComputeShape(plate.InitialGuess(Eigen::VectorXd::Constant(1, 0.4)));
  EXPECT_EQ(rest.samples.size(),
            static_cast<std::size_t>(spec.samples_along * spec.samples_across));
  EXPECT_EQ(bent.samples.size(), rest.samples.size());
  EXPECT_EQ(rest.triangles.size(),
            static_cast<std::size_t>(2 * (spec.samples_along - 1) * (spec.samples_across - 1)));
  EXPECT_NEAR(rest.bounds.min().y(), -spec.width / 2, 1e-12);
  EXPECT_NEAR(rest.bounds.max().y(), spec.width / 2, 1e-12);
  EXPECT_NEAR(rest.bounds.max().x(), spec.length, 1e-12);
  EXPECT_GT(bent.bounds.max().z(), 0.05);
}

TEST(BezierPlate, GraspFramesSitAtTheHeldEdges) {
  const BezierPlate plate(PaperSteelPlate());
  const GraspFrames frames = plate.ComputeGraspFrames(Eigen::VectorXd::Constant(1, 0.42));
  EXPECT_TRUE(frames.X_OA1.isApprox(Pose::Identity()));
  EXPECT_TRUE(frames.X_OA2.translation().isApprox(Eigen::Vector3d(0.42, 0.0, 0.0)));
}

// Continuation starts each step from an extrapolation of converged states (Fig. 4), which a plate
// prepares (model_checks.h says what that must do).
TEST(BezierPlate, PrepareStartKeepsTheHeldEdgesAndRemovesTheStretchOfAnExtrapolation) {
  mechanics_test::ExpectPrepareStartHelpsAnExtrapolation(BezierPlate(PaperSteelPlate()),
                                                         Eigen::VectorXd::Constant(1, 0.42),
                                                         Eigen::VectorXd::Constant(1, 0.41));
}

}  // namespace

}  // namespace deformd::planner
