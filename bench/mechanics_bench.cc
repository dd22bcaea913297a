// Equilibrium solves per model: one cold start and one warm continuation step (Fig. 4 linear
// extrapolation from two converged states), Newton and the paper's conjugate gradient side by side;
// and the model's construction, which includes any start table it builds (bezier_plate).
#include <benchmark/benchmark.h>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace {

using deformd::planner::EquilibriumSolver;
using deformd::planner::SolverOptions;

struct Case {
  deformd::planner::ObjectSpec spec;
  Eigen::VectorXd m0, m1, m2;  // m1 - m0 = m2 - m1: one continuation step from m1 to m2.
};

Case MakeCase(int which) {
  Case c;
  switch (which) {
    case 0:
      c.spec = deformd::planner::PaperSteelPlate();
      c.m0 = Eigen::VectorXd::Constant(1, 0.42);
      c.m1 = Eigen::VectorXd::Constant(1, 0.41);
      break;
    case 1:
      c.spec = deformd::planner::PaperSplinePlate();
      c.m0 = Eigen::Vector3d(0.48, 0.0, 0.1);
      c.m1 = Eigen::Vector3d(0.478, 0.005, 0.12);
      break;
    case 2:
      c.spec = deformd::planner::PaperPipe();
      c.m0.resize(5);
      c.m0 << 0.95, 0.05, 0.03, 0.1, 0.1;
      c.m1.resize(5);
      c.m1 << 0.948, 0.055, 0.035, 0.11, 0.11;
      break;
    default:
      c.spec = deformd::planner::Cable();
      c.m0.resize(6);
      c.m0 << 0.9, 0.1, 0.0, 0.0, 0.0, 0.5;
      c.m1.resize(6);
      c.m1 << 0.89, 0.11, 0.0, 0.0, 0.0, 0.52;
      break;
  }
  c.m2 = 2.0 * c.m1 - c.m0;
  return c;
}

SolverOptions Options(int method) {
  SolverOptions o;
  o.method =
      method == 0 ? SolverOptions::Method::kNewton : SolverOptions::Method::kConjugateGradient;
  return o;
}

void BM_Cold(benchmark::State& state) {
  const Case c = MakeCase(static_cast<int>(state.range(0)));
  const auto model = deformd::planner::MakeModel(c.spec);
  EquilibriumSolver solver(*model, Options(static_cast<int>(state.range(1))));
  int iterations = 0;
  bool converged = true;
  for (auto _ : state) {
    const auto result = solver.SolveCold(c.m1);
    iterations = result.iterations;
    converged = converged && result.converged();
    benchmark::DoNotOptimize(result.energy);
  }
  state.counters["solver_iterations"] = iterations;
  state.counters["converged"] = converged;
  state.SetLabel(std::string(model->type()) + (state.range(1) == 0 ? " newton" : " cg"));
}

void BM_ContinuationStep(benchmark::State& state) {
  const Case c = MakeCase(static_cast<int>(state.range(0)));
  const auto model = deformd::planner::MakeModel(c.spec);
  EquilibriumSolver newton(*model);
  const Eigen::VectorXd x0 = newton.SolveCold(c.m0).x;
  const Eigen::VectorXd x1 = newton.Solve(c.m1, x0).x;
  EquilibriumSolver solver(*model, Options(static_cast<int>(state.range(1))));
  // As FollowConstraintPath predicts a step: extrapolated, constrained, prepared by the model.
  Eigen::VectorXd prediction = 2.0 * x1 - x0;
  model->ApplyConstraint(c.m2, &prediction);
  model->PrepareStart(&prediction);
  int iterations = 0;
  bool converged = true;
  for (auto _ : state) {
    const auto result = solver.Solve(c.m2, prediction);
    iterations = result.iterations;
    converged = converged && result.converged();
    benchmark::DoNotOptimize(result.energy);
  }
  state.counters["solver_iterations"] = iterations;
  state.counters["converged"] = converged;
  state.SetLabel(std::string(model->type()) + (state.range(1) == 0 ? " newton" : " cg"));
}

void BM_MakeModel(benchmark::State& state) {
  const Case c = MakeCase(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const auto model = deformd::planner::MakeModel(c.spec);
    benchmark::DoNotOptimize(model.get());
  }
  state.SetLabel(std::string(deformd::planner::ModelTypeName(c.spec.type)));
}

// range(0): 0 bezier_plate, 1 spline_plate, 2 spring_pipe 32×3×3, 3 elastic_rod 50 edges;
// range(1): 0 Newton, 1 conjugate gradient.
BENCHMARK(BM_Cold)
    ->ArgsProduct({{0, 1, 2, 3}, {0}})
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ContinuationStep)
    ->ArgsProduct({{0, 1, 2, 3}, {0}})
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_Cold)
    ->ArgsProduct({{0, 1, 2, 3}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ContinuationStep)
    ->ArgsProduct({{0, 1, 2, 3}, {1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_MakeModel)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
