// spring_pipe (paper §5.3): derivatives, rest, invariance, the k_lin calibration and bending.
#include "deformd/planner/mechanics/spring_pipe.h"

#include <gtest/gtest.h>

#include <cmath>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "model_checks.h"

namespace deformd::planner {
namespace {

using mechanics_test::GradientError;
using mechanics_test::HessianError;
using mechanics_test::Perturbed;

ObjectSpec SmallPipe() {
  ObjectSpec spec = PaperPipe();
  spec.lattice_n1 = 6;
  return spec;
}

TEST(SpringPipe, AnalyticGradientAndHessianMatchFiniteDifferences) {
  const SpringPipe pipe(SmallPipe());
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd x = Perturbed(pipe.RestState(), 0.004, seed);
    EXPECT_LT(GradientError(pipe, x, 1e-8), 1e-6) << "seed " << seed;
    EXPECT_LT(HessianError(pipe, x, 1e-8), 1e-6) << "seed " << seed;
  }
}

TEST(SpringPipe, RestStateHasZeroEnergyAndGradient) {
  const SpringPipe pipe(PaperPipe());
  Eigen::VectorXd gradient;
  EXPECT_LE(pipe.EnergyAndGradient(pipe.RestState(), &gradient), 1e-20);
  // Rounding of spring lengths: an ulp of the spacing times k_lin.
  EXPECT_LE(gradient.lpNorm<Eigen::Infinity>(), 1e-14 * pipe.linear_stiffness());
}

TEST(SpringPipe, EnergyIsInvariantUnderRigidMotions) {
  const SpringPipe pipe(SmallPipe());
  const Eigen::VectorXd x = Perturbed(pipe.RestState(), 0.004, 9);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  Eigen::VectorXd moved = x;
  for (Eigen::Index p = 0; p < x.size() / 3; ++p) {
    moved.segment<3>(3 * p) = R * x.segment<3>(3 * p) + Eigen::Vector3d(2, -1, 3);
  }
  EXPECT_NEAR(pipe.Energy(moved), pipe.Energy(x), 1e-9 * pipe.Energy(x));
}

// k_lin is calibrated (§5.3) on a uniform stretch along x1 without lateral strain, whose continuum
// energy (Eq. 1-2, small strain) is ½·E(1-ν)/((1+ν)(1-2ν))·ε²·L1·L2·L3. The lattice has no Poisson
// coupling, so pulling the end face is exactly that stretch.
TEST(SpringPipe, UniformStretchGivesTheContinuumEnergyKLinWasCalibratedOn) {
  const ObjectSpec spec = PaperPipe();
  const SpringPipe pipe(spec);
  EquilibriumSolver solver(pipe);
  const double strain = 1e-3;
  Eigen::VectorXd m(5);
  m << spec.length * (1.0 + strain), 0.0, 0.0, 0.0, 0.0;
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const double nu = spec.poisson_ratio;
  const double modulus = spec.youngs_modulus * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
  const double continuum =
      0.5 * modulus * strain * strain * spec.length * spec.width * spec.thickness;
  EXPECT_NEAR(result.energy, continuum, 0.01 * continuum);
  EXPECT_NEAR(result.strains.max_stretch, strain, 1e-9);
}

// A small end rotation α about x2 with the end on the matching circular arc: a uniform moment.
// Euler-Bernoulli gives E_b = EI·α²/(2·L1). The lattice's EI is that of its axial springs, each of
// axial rigidity k_lin·a1 at height z: EI_lattice = k_lin·a1·Σ z² (plane sections stay square, so
// no angular spring works). For 3×3 points that is 2·E(1-ν)/((1+ν)(1-2ν))/E times the continuum
// E·L2·L3³/12 (4.29 for ν = 0.4: §5.3's calibration on uniaxial strain and the lumped section make
// the lattice stiffer in bending than the pipe it stands for). The tolerance is 3 %: on the arc
// each x1 edge is a chord turned by half a cell (α/(2(n1-1))) against the x3 edge of its section,
// so the angular springs resist bending too; the lattice relieves most of it by warping its
// sections and keeps about 2 % (measured: 1.97 % for 32×3×3 and a 40 mm section) on top of the beam
// energy. That share grows as the section thins against the cell length (3.4 % at the shipped
// 10 mm), so the test keeps the 40 mm section its tolerance was measured on.
TEST(SpringPipe, SmallBendAgreesWithEulerBernoulliForTheLatticeSection) {
  ObjectSpec spec = PaperPipe();
  spec.width = 0.04;
  spec.thickness = 0.04;
  const SpringPipe pipe(spec);
  EquilibriumSolver solver(pipe);
  const double alpha = 0.1, L1 = spec.length, R = L1 / alpha;
  Eigen::VectorXd m(5);
  m << R * std::sin(alpha), 0.0, R * (1.0 - std::cos(alpha)), alpha, 0.0;
  const EquilibriumResult result = solver.SolveCold(m);
  ASSERT_TRUE(result.converged());
  EXPECT_TRUE(result.stable);
  const double a1 = L1 / (spec.lattice_n1 - 1);
  double sum_z2 = 0.0;
  for (int j = 0; j < spec.lattice_n2; ++j) {
    for (int k = 0; k < spec.lattice_n3; ++k) {
      const double z = (static_cast<double>(k) / (spec.lattice_n3 - 1) - 0.5) * spec.thickness;
      sum_z2 += z * z;
    }
  }
  const double EI = pipe.linear_stiffness() * a1 * sum_z2;
  const double beam = EI * alpha * alpha / (2.0 * L1);
  EXPECT_GT(result.energy, beam);
  EXPECT_NEAR(result.energy, beam, 0.03 * beam);
  const double nu = spec.poisson_ratio;
  const double continuum_EI = spec.youngs_modulus * spec.width * std::pow(spec.thickness, 3) / 12.0;
  EXPECT_NEAR(EI / continuum_EI, 2.0 * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)), 1e-9);
}

TEST(SpringPipe, ReportsAStretchBeyondTheYieldStrainAsInadmissible) {
  const ObjectSpec spec = PaperPipe();
  const SpringPipe pipe(spec);
  EquilibriumSolver solver(pipe);
  Eigen::VectorXd m(5);
  m << spec.length * 0.5, 0.3, 0.2, 0.4, -0.3;
  const EquilibriumResult bent = solver.SolveCold(m);
  ASSERT_TRUE(bent.converged());
  EXPECT_TRUE(bent.stable);
  m << spec.length * (1.0 + 2.0 * spec.yield_strain), 0.0, 0.0, 0.0, 0.0;
  const EquilibriumResult pulled = solver.SolveCold(m);
  ASSERT_TRUE(pulled.converged());
  EXPECT_FALSE(pulled.admissible());
  EXPECT_GT(pulled.strains.max_stretch, pulled.strains.stretch_limit);
}

TEST(SpringPipe, EndFaceFollowsTheConstraint) {
  const SpringPipe pipe(PaperPipe());
  Eigen::VectorXd m(5);
  m << 0.7, 0.1, -0.2, 0.3, 0.5;
  const Eigen::VectorXd x = pipe.InitialGuess(m);
  const GraspFrames frames = pipe.ComputeGraspFrames(m);
  const int center = pipe.PointIndex(pipe.spec().lattice_n1 - 1, 1, 1);
  EXPECT_TRUE(x.segment<3>(3 * center).isApprox(frames.X_OA2.translation(), 1e-12));
  const Eigen::Vector3d tangent = frames.X_OA2.linear() * Eigen::Vector3d::UnitX();
  EXPECT_TRUE(tangent.isApprox(
      Eigen::Vector3d(std::cos(0.3) * std::cos(0.5), std::cos(0.3) * std::sin(0.5), std::sin(0.3)),
      1e-12));
}

}  // namespace
}  // namespace deformd::planner
