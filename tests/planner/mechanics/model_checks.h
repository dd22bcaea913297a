// Checks every ElasticModel test shares: analytic gradient and Hessian against central finite
// differences, random states around rest, and the closed-form Euler elastica (complete elliptic
// integrals) that the plate models are measured against.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cmath>
#include <random>

#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner::mechanics_test {

// x + uniform noise of size `amplitude` on every coordinate (fixed ones too).
inline Eigen::VectorXd Perturbed(const Eigen::VectorXd& x, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-amplitude, amplitude);
  Eigen::VectorXd y = x;
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] += noise(rng);
  return y;
}

// Largest |analytic - central difference| of the gradient, relative to the largest |gradient|.
inline double GradientError(const ElasticModel& model, const Eigen::VectorXd& x, double step) {
  Eigen::VectorXd gradient;
  model.EnergyAndGradient(x, &gradient);
  EXPECT_NEAR(model.Energy(x), model.EnergyAndGradient(x, &gradient),
              1e-12 * std::abs(model.Energy(x)));
  double worst = 0.0;
  Eigen::VectorXd y = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    y[i] = x[i] + step;
    const double up = model.Energy(y);
    y[i] = x[i] - step;
    const double down = model.Energy(y);
    y[i] = x[i];
    worst = std::max(worst, std::abs((up - down) / (2.0 * step) - gradient[i]));
  }
  return worst / gradient.lpNorm<Eigen::Infinity>();
}

// Largest |analytic - central difference of the gradient| of the Hessian, relative to its largest
// entry; also checks that the stored Hessian is symmetric.
inline double HessianError(const ElasticModel& model, const Eigen::VectorXd& x, double step) {
  Eigen::SparseMatrix<double> sparse;
  model.Hessian(x, &sparse);
  const Eigen::MatrixXd hessian(sparse);
  EXPECT_EQ(hessian.rows(), x.size());
  EXPECT_LE((hessian - hessian.transpose()).lpNorm<Eigen::Infinity>(),
            1e-12 * hessian.lpNorm<Eigen::Infinity>());
  double worst = 0.0;
  Eigen::VectorXd y = x, up, down;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    y[i] = x[i] + step;
    model.EnergyAndGradient(y, &up);
    y[i] = x[i] - step;
    model.EnergyAndGradient(y, &down);
    y[i] = x[i];
    const Eigen::VectorXd column = (up - down) / (2.0 * step);
    worst = std::max(worst, (column - hessian.col(i)).lpNorm<Eigen::Infinity>());
  }
  return worst / hessian.lpNorm<Eigen::Infinity>();
}

// The inflectional Euler elastica of length L whose ends are pushed to a distance d < L:
// d/L = 2E(k)/K(k) - 1 (k the elliptic modulus, std::comp_ellint_* take the modulus).
struct Elastica {
  double k = 0.0;
  double K = 0.0;
  double E = 0.0;
  // Pinned-pinned (one half wave): mid-span deflection k·L/K, energy 8·B·K·(E - (1-k²)K)/L.
  double PinnedDeflection(double L) const { return k * L / K; }
  double PinnedEnergy(double B, double L) const {
    return 8.0 * B * K * (E - (1.0 - k * k) * K) / L;
  }
  // Clamped-clamped (one full wave, L = 4K/λ): mid-span deflection k·L/K, energy four times the
  // pinned one.
  double ClampedDeflection(double L) const { return k * L / K; }
  double ClampedEnergy(double B, double L) const { return 4.0 * PinnedEnergy(B, L); }
};

inline Elastica SolveElastica(double d_over_L) {
  double lo = 0.0, hi = 0.999999;
  for (int i = 0; i < 200; ++i) {
    const double k = 0.5 * (lo + hi);
    const double ratio = 2.0 * std::comp_ellint_2(k) / std::comp_ellint_1(k) - 1.0;
    (ratio > d_over_L ? lo : hi) = k;
  }
  Elastica e;
  e.k = 0.5 * (lo + hi);
  e.K = std::comp_ellint_1(e.k);
  e.E = std::comp_ellint_2(e.k);
  return e;
}

// A plate's PrepareStart on the Fig. 4 extrapolation 2·x(m1) - x(m0) to m2 = 2·m1 - m0: the held
// edges stay exactly where the constraint puts them, the stretch that extrapolating a nearly
// inextensible curve creates (the stiff h·e² term of Eq. 3) at least halves, the energy drops,
// and Newton from it reaches the raw extrapolation's equilibrium.
inline void ExpectPrepareStartHelpsAnExtrapolation(const ElasticModel& plate,
                                                   const Eigen::VectorXd& m0,
                                                   const Eigen::VectorXd& m1) {
  EquilibriumSolver solver(plate);
  const Eigen::VectorXd m2 = 2.0 * m1 - m0;
  const EquilibriumResult first = solver.SolveCold(m0);
  const EquilibriumResult second = solver.Solve(m1, first.x);
  ASSERT_TRUE(first.converged() && second.converged());
  Eigen::VectorXd extrapolated = 2.0 * second.x - first.x;
  plate.ApplyConstraint(m2, &extrapolated);
  Eigen::VectorXd prepared = extrapolated;
  plate.PrepareStart(&prepared);
  for (int i : plate.fixed_indices()) EXPECT_EQ(prepared[i], extrapolated[i]) << "coordinate " << i;
  EXPECT_LT(plate.Strains(prepared).max_stretch, 0.5 * plate.Strains(extrapolated).max_stretch);
  EXPECT_LT(plate.Energy(prepared), plate.Energy(extrapolated));
  const EquilibriumResult from_prepared = solver.Solve(m2, prepared);
  const EquilibriumResult from_raw = solver.Solve(m2, extrapolated);
  ASSERT_TRUE(from_prepared.converged() && from_raw.converged());
  EXPECT_NEAR(from_prepared.energy, from_raw.energy, 1e-9 * from_raw.energy);
}

}  // namespace deformd::planner::mechanics_test
