// elastic_rod (discrete elastic rod, clamped ends): derivatives, rest, invariance, closed forms.
#include "deformd/planner/mechanics/elastic_rod.h"

#include <gtest/gtest.h>

#include <cmath>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "model_checks.h"

namespace deformd::planner {
namespace {

using mechanics_test::GradientError;
using mechanics_test::HessianError;
using mechanics_test::Perturbed;

ObjectSpec ShortRod() {
  ObjectSpec spec = Cable();
  spec.segments = 6;
  return spec;
}

TEST(ElasticRod, AnalyticGradientAndHessianMatchFiniteDifferences) {
  const ElasticRod rod(ShortRod());
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd x = Perturbed(rod.RestState(), 0.05, seed);
    EXPECT_LT(GradientError(rod, x, 1e-7), 1e-6) << "seed " << seed;
    EXPECT_LT(HessianError(rod, x, 1e-7), 1e-6) << "seed " << seed;
  }
}

TEST(ElasticRod, RestStateHasZeroEnergyAndGradient) {
  const ElasticRod rod(Cable());
  Eigen::VectorXd gradient;
  // Up to rounding of the node spacing: an ulp of strain times the axial rigidity E·πr².
  const ObjectSpec spec = Cable();
  const double axial = spec.youngs_modulus * 3.14159265358979323846 * spec.radius * spec.radius;
  const double ulps = 16.0 * 2.2e-16;  // strain of a few ulps
  EXPECT_LE(rod.EnergyAndGradient(rod.RestState(), &gradient),
            0.5 * axial * ulps * ulps * spec.length);
  EXPECT_LE(gradient.lpNorm<Eigen::Infinity>(), 1e-14 * axial);
}

TEST(ElasticRod, EnergyIsInvariantUnderRigidMotions) {
  const ElasticRod rod(ShortRod());
  const Eigen::VectorXd x = Perturbed(rod.RestState(), 0.05, 4);
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(1.3, Eigen::Vector3d(0.2, 1, -0.4).normalized()));
  const Eigen::Vector3d shift(0.5, -2, 1);
  Eigen::VectorXd moved = x;
  const int edges = rod.spec().segments;
  for (int i = 0; i <= edges; ++i) {
    moved.segment<3>(rod.node_offset(i)) = turn * x.segment<3>(rod.node_offset(i)) + shift;
  }
  for (int j = 0; j <= edges + 1; ++j) {
    const Eigen::Vector4d q = x.segment<4>(rod.frame_offset(j));
    const Eigen::Quaterniond r = turn * Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    moved.segment<4>(rod.frame_offset(j)) = Eigen::Vector4d(r.w(), r.x(), r.y(), r.z());
  }
  EXPECT_NEAR(rod.Energy(moved), rod.Energy(x), 1e-9 * rod.Energy(x));
}

TEST(ElasticRod, PureTwistGivesGJTauSquaredOverTwoL) {
  const ObjectSpec spec = Cable();
  const ElasticRod rod(spec);
  EquilibriumSolver solver(rod);
  const double angle = 1.5, L = spec.length;
  Eigen::VectorXd m(6);
  m << L, 0, 0, angle, 0, 0;
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const double tau = angle / L;
  const double expected = rod.torsional_stiffness() * tau * tau * L / 2.0;
  EXPECT_NEAR(result.energy, expected, 0.01 * expected);
}

TEST(ElasticRod, EndsRotatedToACircularArcGiveEIKappaSquaredLOverTwo) {
  const ObjectSpec spec = Cable();
  const ElasticRod rod(spec);
  EquilibriumSolver solver(rod);
  const double alpha = 2.0, L = spec.length, R = L / alpha;
  Eigen::VectorXd m(6);
  m << R * std::sin(alpha), R * (1.0 - std::cos(alpha)), 0, 0, 0, alpha;
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const double kappa = alpha / L;
  const double expected = rod.bending_stiffness() * kappa * kappa * L / 2.0;
  EXPECT_NEAR(result.energy, expected, 0.01 * expected);
  EXPECT_NEAR(result.strains.max_curvature, kappa, 0.01 * kappa);
  EXPECT_TRUE(result.admissible());
}

TEST(ElasticRod, ReportsAStretchBeyondTheLimitAsInadmissible) {
  const ObjectSpec spec = Cable();  // e_max = 0.02.
  const ElasticRod rod(spec);
  EquilibriumSolver solver(rod);
  Eigen::VectorXd m(6);
  m << spec.length * 1.03, 0, 0, 0, 0, 0;
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_FALSE(result.admissible());
  EXPECT_NEAR(result.strains.max_stretch, 0.03, 1e-6);
}

}  // namespace
}  // namespace deformd::planner
