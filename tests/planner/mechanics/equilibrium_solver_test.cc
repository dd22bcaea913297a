// The equilibrium solver: stability (Definition 3), admissibility (Definition 4), the conjugate
// gradient baseline and continuation with the Fig. 4 extrapolation.
#include "deformd/planner/mechanics/equilibrium_solver.h"

#include <gtest/gtest.h>

#include "deformd/planner/mechanics/bezier_plate.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/mechanics/spline_plate.h"

namespace deformd::planner {
namespace {

Eigen::VectorXd D(double d) { return Eigen::VectorXd::Constant(1, d); }

// The flat plate pushed together is an equilibrium (the energy is even in x3), but not a minimum:
// Newton from a perfectly straight start stays on it and must say it is unstable.
TEST(EquilibriumSolver, ReportsTheFlatCompressedPlateAsAnUnstableEquilibrium) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  const Eigen::VectorXd m = D(0.45);
  Eigen::VectorXd straight = plate.RestState() * (0.45 / 0.5);
  const EquilibriumResult result = solver.Solve(m, straight);
  ASSERT_TRUE(result.converged());
  EXPECT_FALSE(result.stable);
  EXPECT_EQ(result.x.tail(result.x.size() / 2).size(), result.x.size() / 2);
  for (Eigen::Index p = 0; p < result.x.size() / 2; ++p) EXPECT_EQ(result.x[2 * p + 1], 0.0);
  // The buckled shape at the same constraint is stable and has less energy.
  const EquilibriumResult buckled = solver.SolveCold(m);
  ASSERT_TRUE(buckled.converged());
  EXPECT_TRUE(buckled.stable);
  EXPECT_LT(buckled.energy, result.energy);
}

TEST(EquilibriumSolver, ReportsABendBeyondTheElasticLimitAsInadmissible) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  const EquilibriumResult gentle = solver.SolveCold(D(0.48));
  ASSERT_TRUE(gentle.converged());
  EXPECT_TRUE(gentle.admissible());
  EXPECT_LT(gentle.strains.max_curvature, gentle.strains.curvature_limit);
  const EquilibriumResult sharp = solver.SolveCold(D(0.25));
  ASSERT_TRUE(sharp.converged());
  EXPECT_TRUE(sharp.stable);
  EXPECT_FALSE(sharp.admissible());
  EXPECT_GT(sharp.strains.max_curvature, sharp.strains.curvature_limit);
  EXPECT_NEAR(sharp.strains.curvature_limit, 2.0 * (350e6 / 210e9) / 0.0005, 1e-9);
}

// A 5 mm plate: on the 0.5 mm one the baseline needs some 10^4 iterations (the membrane-to-
// bending stiffness ratio is (L/h)²), too slow for a unit test under the sanitizers.
TEST(EquilibriumSolver, ConjugateGradientBaselineReachesTheNewtonEquilibrium) {
  ObjectSpec spec = PaperSteelPlate();
  spec.thickness = 0.005;
  spec.yield_strain = 0.0;
  spec.max_stretch = 0.01;
  spec.max_curvature = 100.0;
  const BezierPlate plate(spec);
  EquilibriumSolver newton(plate);
  SolverOptions options;
  options.method = SolverOptions::Method::kConjugateGradient;
  options.gradient_tolerance = 1e-6;
  EquilibriumSolver cg(plate, options);
  const EquilibriumResult a = newton.SolveCold(D(0.45));
  const EquilibriumResult b = cg.SolveCold(D(0.45));
  ASSERT_TRUE(a.converged());
  ASSERT_TRUE(b.converged()) << "CG stopped after " << b.iterations << " iterations, gradient "
                             << b.gradient_norm;
  EXPECT_NEAR(b.energy, a.energy, 1e-4 * a.energy);
  EXPECT_GT(b.iterations, a.iterations);
}

TEST(EquilibriumSolver, WarmStartFromTheEquilibriumConvergesAtOnce) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  const EquilibriumResult cold = solver.SolveCold(D(0.4));
  ASSERT_TRUE(cold.converged());
  const EquilibriumResult warm = solver.Solve(D(0.4), cold.x);
  ASSERT_TRUE(warm.converged());
  EXPECT_LE(warm.iterations, 1);
  EXPECT_NEAR(warm.energy, cold.energy, 1e-9 * cold.energy);
}

TEST(EquilibriumSolver, RefusesAConstraintOfTheWrongSize) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  try {
    solver.SolveCold(Eigen::VectorXd::Zero(3));
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "constraint must have 1 values, got 3");
  }
}

TEST(FollowConstraintPath, FollowsTheBucklingBranchAndMatchesColdSolves) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  const EquilibriumResult start = solver.SolveCold(D(0.49));
  ASSERT_TRUE(start.converged());
  ContinuationOptions options;
  options.steps = 8;
  const ContinuationResult path = FollowConstraintPath(solver, D(0.49), start.x, D(0.41), options);
  ASSERT_EQ(path.status, ContinuationResult::Status::kOk) << "failed at " << path.failed_step;
  ASSERT_EQ(path.states.size(), 9u);
  EXPECT_EQ(path.failed_step, -1);
  EXPECT_GT(path.max_step_displacement, 0.0);
  const EquilibriumResult end = solver.SolveCold(D(0.41));
  EXPECT_NEAR(plate.Energy(path.states.back()), end.energy, 1e-8 * end.energy);
}

TEST(FollowConstraintPath, RefusesAStepThatLosesStability) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  // Start on the flat compressed (unstable) equilibrium: every step stays flat and unstable.
  const EquilibriumResult flat = solver.Solve(D(0.47), plate.RestState() * (0.47 / 0.5));
  ASSERT_TRUE(flat.converged());
  const ContinuationResult path = FollowConstraintPath(solver, D(0.47), flat.x, D(0.44));
  EXPECT_EQ(path.status, ContinuationResult::Status::kUnstable);
  EXPECT_EQ(path.failed_step, 1);
}

TEST(FollowConstraintPath, RefusesAStepThatMovesFartherThanTheJumpLimit) {
  const BezierPlate plate(PaperSteelPlate());
  EquilibriumSolver solver(plate);
  const EquilibriumResult start = solver.SolveCold(D(0.495));
  ASSERT_TRUE(start.converged());
  ContinuationOptions options;
  options.steps = 1;  // one coarse step: the arch rises by far more than the limit.
  options.max_jump = 0.02;
  const ContinuationResult path = FollowConstraintPath(solver, D(0.495), start.x, D(0.4), options);
  EXPECT_EQ(path.status, ContinuationResult::Status::kBranchJump);
  EXPECT_EQ(path.failed_step, 1);
  EXPECT_EQ(path.states.size(), 1u);
}

// Tilting one held edge of an arch bulging up makes it snap through to bulging down (the cold
// solves flip near θ = 0.2). Followed from the upper branch, the arch holds until the fold near
// θ = 0.6 and then jumps: the continuation must refuse that step, at the same place however fine
// the steps. Limits are lifted so that only the branch decides.
TEST(FollowConstraintPath, RefusesTheSnapThroughOfAClampedArch) {
  ObjectSpec spec = PaperSplinePlate();
  spec.yield_strain = 0.0;
  spec.max_stretch = 0.5;
  spec.max_curvature = 1000.0;
  const SplinePlate plate(spec);
  EquilibriumSolver solver(plate);
  const Eigen::Vector3d m0(0.45, 0.0, 0.0), m1(0.45, 0.0, 1.5);
  const EquilibriumResult start = solver.SolveCold(m0);
  ASSERT_TRUE(start.converged());
  ASSERT_GT(plate.ProfilePoint(start.x, 0.5).y(), 0.05);
  double fold[2] = {0.0, 0.0};
  const int steps[2] = {10, 30};
  for (int i = 0; i < 2; ++i) {
    ContinuationOptions options;
    options.steps = steps[i];
    const ContinuationResult path = FollowConstraintPath(solver, m0, start.x, m1, options);
    ASSERT_EQ(path.status, ContinuationResult::Status::kBranchJump) << steps[i] << " steps";
    ASSERT_GT(path.failed_step, 1);
    fold[i] = 1.5 * path.failed_step / steps[i];
    // Every accepted state is on the upper branch and stable.
    for (const Eigen::VectorXd& x : path.states) {
      EXPECT_GT(plate.ProfilePoint(x, 0.5).y(), 0.0);
      EXPECT_TRUE(solver.IsStable(x));
    }
  }
  EXPECT_NEAR(fold[0], fold[1], 1.5 / steps[0]);
  EXPECT_GT(fold[1], 0.3);
  // Turning the other way stiffens the arch: no jump.
  const ContinuationResult back =
      FollowConstraintPath(solver, m0, start.x, Eigen::Vector3d(0.45, 0.0, -1.5));
  EXPECT_EQ(back.status, ContinuationResult::Status::kOk);
}

TEST(EquilibriumSolver, ReportedStabilityAgreesWithAFreshFactorisation) {
  for (const ObjectSpec& spec : {PaperSteelPlate(), PaperSplinePlate(), PaperPipe(), Cable()}) {
    const auto model = MakeModel(spec);
    EquilibriumSolver solver(*model);
    Eigen::VectorXd m(model->num_constraints());
    for (Eigen::Index i = 0; i < m.size(); ++i) {
      m[i] = 0.3 * spec.constraints[static_cast<std::size_t>(i)].min +
             0.7 * spec.constraints[static_cast<std::size_t>(i)].max;
    }
    const EquilibriumResult result = solver.SolveCold(m);
    ASSERT_TRUE(result.converged()) << spec.name;
    EXPECT_EQ(result.stable, solver.IsStable(result.x)) << spec.name;
  }
}

}  // namespace
}  // namespace deformd::planner
