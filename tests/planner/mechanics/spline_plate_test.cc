// spline_plate (paper §5.2): derivatives, rest, invariance and the clamped-clamped Euler elastica.
#include "deformd/planner/mechanics/spline_plate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "model_checks.h"

namespace deformd::planner {
namespace {

using mechanics_test::GradientError;
using mechanics_test::HessianError;
using mechanics_test::Perturbed;

TEST(SplinePlate, AnalyticGradientAndHessianMatchFiniteDifferences) {
  const SplinePlate plate(PaperSplinePlate());
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd x = Perturbed(plate.RestState(), 0.02, seed);
    EXPECT_LT(GradientError(plate, x, 1e-7), 1e-6) << "seed " << seed;
    EXPECT_LT(HessianError(plate, x, 1e-7), 1e-6) << "seed " << seed;
  }
}

TEST(SplinePlate, RestStateHasZeroEnergyAndGradient) {
  const ObjectSpec spec = PaperSplinePlate();
  const SplinePlate plate(spec);
  Eigen::VectorXd gradient;
  // Up to rounding of |S'|² - L² (see the bezier_plate test).
  const double axial_stiffness = spec.youngs_modulus * spec.width * spec.thickness;
  EXPECT_LE(plate.EnergyAndGradient(plate.RestState(), &gradient),
            1e-30 * axial_stiffness * spec.length);
  EXPECT_LE(gradient.lpNorm<Eigen::Infinity>(), 1e-14 * axial_stiffness);
}

TEST(SplinePlate, EnergyIsInvariantUnderRigidMotionsOfThePlane) {
  const ObjectSpec spec = PaperSplinePlate();
  const SplinePlate plate(spec);
  const Eigen::VectorXd x = Perturbed(plate.RestState(), 0.02, 5);
  const Eigen::Rotation2Dd rotation(-1.1);
  const Eigen::Vector2d translation(0.7, 0.2);
  const int n = spec.segments;
  // Rotate points and vectors; V_n = b(cos θ, sin θ) turns by adding the angle to θ.
  Eigen::VectorXd moved = x;
  for (int i = 0; i <= n; ++i)
    moved.segment<2>(4 * i) = rotation * x.segment<2>(4 * i) + translation;
  for (int i = 0; i < n; ++i) moved.segment<2>(4 * i + 2) = rotation * x.segment<2>(4 * i + 2);
  moved[4 * n + 3] = x[4 * n + 3] - 1.1;
  EXPECT_NEAR(plate.Energy(moved), plate.Energy(x), 1e-10 * plate.Energy(x));
}

// θ = ξ3 = 0: the clamped-clamped first-mode elastica. The paper's 4 control points (3 segments)
// are 2.5 % high in energy at d = 0.9 L, and the shipped 4 segments 0.6 % low at d = 0.7 L, so the
// closed form is met with 8 segments.
class SplineElastica : public ::testing::TestWithParam<double> {};

TEST_P(SplineElastica, MatchesTheClampedClampedEulerElastica) {
  ObjectSpec spec = PaperSplinePlate();
  spec.segments = 8;
  const SplinePlate plate(spec);
  EquilibriumSolver solver(plate);
  const double L = spec.length;
  const Eigen::Vector3d m(GetParam() * L, 0.0, 0.0);
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const mechanics_test::Elastica elastica = mechanics_test::SolveElastica(GetParam());
  const double B = spec.youngs_modulus * spec.width * std::pow(spec.thickness, 3) /
                   (12.0 * (1.0 - spec.poisson_ratio * spec.poisson_ratio));
  const double energy = elastica.ClampedEnergy(B, L);
  const double deflection = elastica.ClampedDeflection(L);
  EXPECT_NEAR(result.energy, energy, 0.005 * energy);
  EXPECT_NEAR(plate.ProfilePoint(result.x, 0.5).y(), deflection, 0.01 * deflection);
}

INSTANTIATE_TEST_SUITE_P(EndsPushedTo, SplineElastica, ::testing::Values(0.9, 0.7, 0.5));

TEST(SplinePlate, HeldEdgesKeepTheirTangents) {
  const SplinePlate plate(PaperSplinePlate());
  EquilibriumSolver solver(plate);
  const Eigen::Vector3d m(0.4, 0.05, 0.6);
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  const double du = 1e-6;
  const Eigen::Vector2d start =
      plate.ProfilePoint(result.x, du) - plate.ProfilePoint(result.x, 0.0);
  const Eigen::Vector2d end =
      plate.ProfilePoint(result.x, 1.0) - plate.ProfilePoint(result.x, 1.0 - du);
  EXPECT_NEAR(std::atan2(start.y(), start.x()), 0.0, 1e-5);
  EXPECT_NEAR(std::atan2(end.y(), end.x()), 0.6, 1e-5);
  EXPECT_TRUE(plate.ProfilePoint(result.x, 1.0).isApprox(Eigen::Vector2d(0.4, 0.05), 1e-12));
  const GraspFrames frames = plate.ComputeGraspFrames(m);
  EXPECT_TRUE((frames.X_OA2.linear() * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d(std::cos(0.6), 0.0, std::sin(0.6)), 1e-12));
}

// The library seeds both buckled branches through num_branches() / BranchInitialGuess: with the
// held edges level and parallel the plate buckles up or down, two stable mirror-image equilibria.
TEST(SplinePlate, MirrorBranchGuessFindsTheOtherBuckledEquilibrium) {
  const SplinePlate plate(PaperSplinePlate());
  ASSERT_EQ(plate.num_branches(), 2);
  const Eigen::Vector3d m(0.48, 0.0, 0.0);
  EquilibriumSolver solver(plate);
  const EquilibriumResult up = solver.Solve(m, plate.BranchInitialGuess(m, 0));
  const EquilibriumResult down = solver.Solve(m, plate.BranchInitialGuess(m, 1));
  ASSERT_TRUE(up.converged());
  ASSERT_TRUE(down.converged());
  EXPECT_TRUE(up.stable);
  EXPECT_TRUE(down.stable);
  EXPECT_NEAR(down.energy, up.energy, 1e-6 * up.energy);
  const Shape up_shape = plate.ComputeShape(up.x), down_shape = plate.ComputeShape(down.x);
  const Eigen::Vector3d mid_up = up_shape.samples[up_shape.samples.size() / 2];
  const Eigen::Vector3d mid_down = down_shape.samples[down_shape.samples.size() / 2];
  EXPECT_GT(mid_up.z(), 0.01);
  EXPECT_NEAR(mid_down.z(), -mid_up.z(), 1e-6);
  const Eigen::VectorXd guess = plate.BranchInitialGuess(m, 1);
  Eigen::VectorXd constrained = guess;
  plate.ApplyConstraint(m, &constrained);
  EXPECT_EQ(guess, constrained) << "the mirror guess satisfies m";
}

// Continuation starts each step from an extrapolation of converged states (Fig. 4), which a plate
// prepares (model_checks.h says what that must do).
TEST(SplinePlate, PrepareStartKeepsTheHeldEdgesAndRemovesTheStretchOfAnExtrapolation) {
  mechanics_test::ExpectPrepareStartHelpsAnExtrapolation(SplinePlate(PaperSplinePlate()),
                                                         Eigen::Vector3d(0.48, 0.0, 0.1),
                                                         Eigen::Vector3d(0.478, 0.005, 0.12));
}

}  // namespace

}  // namespace deformd::planner
