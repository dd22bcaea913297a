// deformctl solve: one equilibrium of an object file's model under a constraint m.
#include <CLI/CLI.hpp>
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/service/cli.h"
#include "deformd/service/object_file.h"

namespace deformd::service {
namespace {

struct SolveOptions {
  std::string object;
  std::string constraint;
  std::string solver = "newton";
  bool json = false;
};

Eigen::VectorXd ParseConstraint(const std::string& text, const planner::ElasticModel& model) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw std::runtime_error("--constraint: \"" + item + "\" is not a number");
    }
  }
  const auto& parameters = model.constraint_parameters();
  if (values.size() != parameters.size()) {
    std::string names;
    for (const auto& p : parameters) names += (names.empty() ? "" : ",") + p.name;
    throw std::runtime_error("--constraint: " + std::string(model.type()) + " needs " +
                             std::to_string(parameters.size()) + " values (" + names + "), got " +
                             std::to_string(values.size()));
  }
  Eigen::VectorXd m(static_cast<Eigen::Index>(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i) {
    const planner::ConstraintParameter& p = parameters[i];
    if (!(values[i] >= p.min && values[i] <= p.max)) {
      std::ostringstream message;
      message << "--constraint: " << p.name << " = " << values[i] << " " << p.unit
              << " is outside the object's range [" << p.min << ", " << p.max << "]";
      throw std::runtime_error(message.str());
    }
    m[static_cast<Eigen::Index>(i)] = values[i];
  }
  return m;
}

const char* StatusName(planner::EquilibriumResult::Status status) {
  switch (status) {
    case planner::EquilibriumResult::Status::kConverged:
      return "converged";
    case planner::EquilibriumResult::Status::kMaxIterations:
      return "max_iterations";
    case planner::EquilibriumResult::Status::kFailed:
      return "failed";
  }
  return "unknown";
}

void RunSolve(const SolveOptions& options) {
  const planner::ObjectSpec spec = LoadObjectFile(options.object);
  const auto model = planner::MakeModel(spec);
  const Eigen::VectorXd m = ParseConstraint(options.constraint, *model);
  planner::SolverOptions solver_options;
  if (options.solver == "cg") {
    solver_options.method = planner::SolverOptions::Method::kConjugateGradient;
  } else if (options.solver != "newton") {
    throw std::runtime_error("--solver must be newton or cg, got \"" + options.solver + "\"");
  }
  planner::EquilibriumSolver solver(*model, solver_options);
  const auto start = std::chrono::steady_clock::now();
  const planner::EquilibriumResult result = solver.SolveCold(m);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.json) {
    nlohmann::json out;
    out["object"] = {{"name", spec.name},
                     {"model", std::string(model->type())},
                     {"length", spec.length},
                     {"youngs_modulus", spec.youngs_modulus},
                     {"poisson_ratio", spec.poisson_ratio}};
    if (spec.type == planner::ModelType::kElasticRod) {
      out["object"]["radius"] = spec.radius;
      out["object"]["segments"] = spec.segments;
    } else {
      out["object"]["width"] = spec.width;
      out["object"]["thickness"] = spec.thickness;
      if (spec.type == planner::ModelType::kSpringPipe) {
        out["object"]["lattice"] = {spec.lattice_n1, spec.lattice_n2, spec.lattice_n3};
      }
    }
    out["constraint"] = std::vector<double>(m.data(), m.data() + m.size());
    out["solver"] = options.solver;
    out["status"] = StatusName(result.status);
    out["energy"] = result.energy;
    out["stable"] = result.stable;
    out["admissible"] = result.admissible();
    out["max_stretch"] = result.strains.max_stretch;
    out["max_curvature"] = result.strains.max_curvature;
    out["stretch_limit"] = result.strains.stretch_limit;
    out["curvature_limit"] = result.strains.curvature_limit;
    out["iterations"] = result.iterations;
    out["gradient_norm"] = result.gradient_norm;
    out["time_s"] = seconds;
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "object      " << spec.name << " (" << model->type() << ")\n"
              << "status      " << StatusName(result.status) << "\n"
              << "energy      " << result.energy << " J\n"
              << "stable      " << (result.stable ? "yes" : "no") << "\n"
              << "admissible  " << (result.admissible() ? "yes" : "no") << "\n"
              << "stretch     " << result.strains.max_stretch << " (limit "
              << result.strains.stretch_limit << ")\n"
              << "curvature   " << result.strains.max_curvature << " (limit "
              << result.strains.curvature_limit << ")\n"
              << "iterations  " << result.iterations << "\n"
              << "time        " << seconds * 1e3 << " ms\n";
  }
}

}  // namespace

void AddSolveCommand(CLI::App& app, int& exit_code) {
  auto options = std::make_shared<SolveOptions>();
  CLI::App* cmd =
      app.add_subcommand("solve", "Solve one equilibrium of an object under a constraint");
  cmd->add_option("--object", options->object, "Object file (deploy/objects/*.yaml)")->required();
  cmd->add_option("--constraint", options->constraint,
                  "Constraint values m, comma separated, in the object's order and units")
      ->required();
  cmd->add_option("--solver", options->solver, "newton (default) or cg (the paper's baseline)");
  cmd->add_flag("--json", options->json, "Print JSON, with the object's parameters as read");
  cmd->callback([options, &exit_code] {
    try {
      RunSolve(*options);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
    exit_code = 0;
  });
}

}  // namespace deformd::service
