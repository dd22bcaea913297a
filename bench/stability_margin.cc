// stability_margin: whether a scenario's path could have its stability proved without a Cholesky
// factorisation per state. A state whose free Hessian H is within ‖H − H₀‖₂ < λ_min(H₀) of a proven
// state H₀ is positive definite by Weyl's inequality; this measures λ_min along the planned path
// and the change of H between neighbouring planner states, bounded by min(‖ΔH‖_F, ‖ΔH‖_∞).
#include <CLI/CLI.hpp>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "deformd/perception/collision_checker.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace {

using namespace deformd;

// The Hessian of x restricted to the coordinates the constraint leaves free, dense.
Eigen::MatrixXd FreeHessian(const planner::ElasticModel& model, const std::vector<int>& free,
                            const Eigen::VectorXd& x) {
  Eigen::SparseMatrix<double> h;
  model.Hessian(x, &h);
  const Eigen::MatrixXd full(h);
  const int n = static_cast<int>(free.size());
  Eigen::MatrixXd f(n, n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) f(a, b) = full(free[a], free[b]);
  return f;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "stability_margin: plans a scenario and measures, along the path, the free Hessian's least "
      "eigenvalue against the change of the Hessian between neighbouring planner states (how far "
      "a Weyl-inequality certificate of stability would reach). A table on stdout.");
  std::string scenario_path;
  int stride = 1;
  app.add_option("scenario", scenario_path, "Scenario file (.yaml)")->required();
  app.add_option("--stride", stride, "Measure every stride-th planner state (default 1)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    const service::Scenario s = service::LoadScenario(scenario_path);
    const service::ScenarioLibrary lib = service::ObtainLibrary(s, std::nullopt);
    const auto world = service::BuildScenarioWorld(s);
    const perception::WorldCollisionChecker checker(world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    planner::RoadmapPlanner planner(*lib.library, s.bounds, s.roadmap, s.resolution, s.seed);
    const planner::PlanResult r = planner.Plan(service::ScenarioQuery(s), checker);
    if (!r.solved()) {
      std::fprintf(stderr, "stability_margin: the scenario was not solved: %s\n",
                   r.message.c_str());
      return 1;
    }
    const planner::ElasticModel& model = lib.library->model();
    const std::set<int> fixed(model.fixed_indices().begin(), model.fixed_indices().end());
    std::vector<int> free;
    for (int i = 0; i < model.num_coordinates(); ++i)
      if (fixed.count(i) == 0) free.push_back(i);
    std::vector<double> lmin, ratio;
    double lmax = 0.0;
    std::size_t certified = 0, repeated = 0, k = 0;
    Eigen::MatrixXd previous;
    double previous_lmin = 0.0;
    for (const planner::PathSegment& segment : r.path.segments) {
      for (const planner::PathState& state : segment.states) {
        if (k++ % static_cast<std::size_t>(stride) != 0) continue;
        const Eigen::MatrixXd h = FreeHessian(model, free, state.x);
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h, Eigen::EigenvaluesOnly);
        const double l0 = eig.eigenvalues()(0);
        lmax = std::max(lmax, eig.eigenvalues()(eig.eigenvalues().size() - 1));
        lmin.push_back(l0);
        if (previous.size() != 0) {
          const Eigen::MatrixXd d = h - previous;
          const double bound = std::min(d.norm(), d.cwiseAbs().rowwise().sum().maxCoeff());
          if (bound == 0.0) {
            ++repeated;  // the same state again (a segment starts where the last one ended).
          } else {
            const double q = bound / std::min(l0, previous_lmin);
            ratio.push_back(q);
            if (q < 1.0) ++certified;
          }
        }
        previous = h;
        previous_lmin = l0;
      }
    }
    std::printf(
        "| scenario | states | free coordinates | λ_min least / median | λ_max | "
        "‖ΔH‖/λ_min least / median | certified by a neighbour | repeated states |\n"
        "|---|---|---|---|---|---|---|---|\n");
    std::printf("| %s | %zu | %zu | %.3g / %.3g | %.3g | %.3g / %.3g | %zu of %zu | %zu |\n",
                s.name.c_str(), lmin.size(), free.size(),
                *std::min_element(lmin.begin(), lmin.end()), Median(lmin), lmax,
                ratio.empty() ? 0.0 : *std::min_element(ratio.begin(), ratio.end()), Median(ratio),
                certified, ratio.size(), repeated);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stability_margin: %s\n", e.what());
    return 1;
  }
}
