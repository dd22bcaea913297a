// deformctl plan-offline: solve one scenario file end to end (library, map, roadmap, path,
// validation) without the service, and write the path as samples.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/roadmap/workspace_roadmap.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/cli.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

struct PlanOfflineArgs {
  std::string scenario;
  std::string library;
  std::string workspace_roadmap;
  std::optional<std::uint64_t> seed;
  std::optional<double> deadline_ms;
  std::optional<double> clearance;
  bool validate = false;
  bool rigid = false;
  bool json = false;
  std::string out;
  planner::PathQuality quality = planner::PathQuality::kBest;
};

nlohmann::json PoseJson(const planner::Pose& X) {
  const Eigen::Quaterniond q(X.rotation());
  return {{"xyz", {X.translation().x(), X.translation().y(), X.translation().z()}},
          {"quat_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

void WritePath(const std::string& path, const std::vector<planner::TrajectorySample>& samples,
               const planner::ElasticModel& model) {
  const bool csv = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  std::ostringstream body;
  if (csv) {
    body << "t";
    for (const auto& p : model.constraint_parameters()) body << "," << p.name;
    for (const char* frame : {"O", "A1", "A2"}) {
      for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"})
        body << "," << frame << "_" << c;
    }
    body << "\n" << std::setprecision(10);
    for (const auto& s : samples) {
      body << s.t;
      for (Eigen::Index i = 0; i < s.m.size(); ++i) body << "," << s.m[i];
      for (const planner::Pose* X : {&s.X_WO, &s.X_WA1, &s.X_WA2}) {
        const Eigen::Quaterniond q(X->rotation());
        body << "," << X->translation().x() << "," << X->translation().y() << ","
             << X->translation().z() << "," << q.w() << "," << q.x() << "," << q.y() << ","
             << q.z();
      }
      body << "\n";
    }
  } else {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& s : samples) {
      j.push_back({{"t", s.t},
                   {"m", std::vector<double>(s.m.data(), s.m.data() + s.m.size())},
                   {"X_WO", PoseJson(s.X_WO)},
                   {"X_WA1", PoseJson(s.X_WA1)},
                   {"X_WA2", PoseJson(s.X_WA2)}});
    }
    body << j.dump(1) << "\n";
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("cannot write the path to " + path);
  file << body.str();
  if (!file.flush()) throw std::runtime_error("cannot write the path to " + path);
}

int RunPlanOffline(const PlanOfflineArgs& args) {
  Scenario scenario = LoadScenario(args.scenario);
  if (!scenario.has_query) {
    throw std::runtime_error("scenario " + args.scenario +
                             " names no start and goal (it is for serving only): nothing to plan");
  }
  if (args.clearance) {
    if (!(*args.clearance >= 0.0) || *args.clearance > 10.0) {
      throw std::runtime_error("--clearance must be between 0 and 10 m");
    }
    scenario.clearance = *args.clearance;
  }
  if (args.seed) scenario.seed = *args.seed;
  ScenarioLibrary lib =
      ObtainLibrary(scenario, args.library.empty() ? std::nullopt : std::optional(args.library));
  const auto world = BuildScenarioWorld(scenario);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  if (args.rigid) scenario.roadmap.rigid = true;
  std::unique_ptr<planner::RoadmapPlanner> loaded;
  double load_seconds = 0.0, apply_seconds = 0.0;
  planner::ChangeReport applied;
  if (!args.workspace_roadmap.empty()) {
    auto t0 = std::chrono::steady_clock::now();
    loaded = planner::LoadWorkspaceRoadmap(args.workspace_roadmap, *lib.library, scenario.bounds,
                                           scenario.roadmap);
    if (std::abs(loaded->map_resolution() - world->resolution()) > 1e-9) {
      throw std::runtime_error("workspace roadmap " + args.workspace_roadmap +
                               " refused: grown for maps of " +
                               std::to_string(loaded->map_resolution()) + " m, the map's is " +
                               std::to_string(world->resolution()) + " m");
    }
    const auto t1 = std::chrono::steady_clock::now();
    applied = ApplyToWorkspaceRoadmap(*loaded, *world);
    load_seconds = std::chrono::duration<double>(t1 - t0).count();
    apply_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  std::optional<planner::RoadmapPlanner> fresh;
  if (!loaded) {
    fresh.emplace(*lib.library, scenario.bounds, scenario.roadmap, scenario.resolution,
                  scenario.seed);
  }
  planner::RoadmapPlanner& planner = loaded ? *loaded : *fresh;
  planner::PlanQuery query = ScenarioQuery(scenario);
  query.quality = args.quality;
  if (args.deadline_ms) {
    if (!(*args.deadline_ms > 0.0)) throw std::runtime_error("--deadline-ms must be positive");
    query.budget.deadline =
        std::chrono::steady_clock::now() +
        std::chrono::microseconds(static_cast<std::int64_t>(*args.deadline_ms * 1000.0));
  }
  const planner::PlanResult result = planner.Plan(query, checker);
  std::optional<planner::ValidationReport> validation;
  if (args.validate && result.solved()) {
    validation = planner::ValidatePath(result.path, lib.library->model(), checker,
                                       scenario.bounds.workspace);
  }
  std::vector<planner::TrajectorySample> samples;
  if (result.solved()) {
    samples = planner::TimeParameterize(result.path, lib.library->model(), scenario.limits,
                                        scenario.sample_rate_hz, false);
    if (!args.out.empty()) WritePath(args.out, samples, lib.library->model());
  }
  const planner::PlanStats& st = result.stats;
  if (args.json) {
    nlohmann::json j = {
        {"scenario", scenario.name},
        {"status", planner::ToString(result.status)},
        {"message", result.message},
        {"seed", scenario.seed},
        {"library",
         {{"source", lib.source},
          {"path", lib.path},
          {"seconds", lib.seconds},
          {"deformations", lib.library->num_deformations()},
          {"edges", lib.library->num_edges()}}},
        {"planning_seconds", st.seconds},
        {"quality", planner::ToString(query.quality)},
        {"roadmap",
         {{"nodes", st.nodes}, {"edges", st.edges}, {"components", planner.NumComponents()}}},
        {"collision_checks", st.collision_checks},
        {"edges_checked", st.edges_checked},
        {"growth_rounds", st.growth_rounds},
        {"distinct_deformations", st.distinct_deformations},
        {"path_length", st.path_length},
        {"samples", samples.size()},
        {"duration", samples.empty() ? 0.0 : samples.back().t}};
    nlohmann::json stages;
    for (const auto& [name, stage] :
         {std::pair<const char*, const planner::PlanStage*>{"query_ends", &st.query_ends},
          {"growth", &st.growth},
          {"search", &st.search},
          {"node_checks", &st.node_checks},
          {"edge_checks", &st.edge_checks},
          {"shortcut", &st.shortcut}}) {
      stages[name] = {
          {"runs", stage->runs}, {"checks", stage->checks}, {"seconds", stage->seconds}};
    }
    j["stages"] = stages;
    if (result.solved()) {
      j["returned"] = planner::ToString(result.returned);
      j["length_bound"] = result.length_bound;
    }
    if (validation) {
      j["validation"] = {{"valid", validation->valid},
                         {"failed_check", planner::ToString(validation->failed)},
                         {"reason", validation->reason},
                         {"min_clearance_m", validation->min_clearance_m},
                         {"clearance_m", validation->clearance_m},
                         {"equilibria_solved", validation->equilibria_solved},
                         {"collision_checks", validation->collision_checks}};
    }
    if (loaded) {
      j["workspace_roadmap"] = {{"path", args.workspace_roadmap},
                                {"load_seconds", load_seconds},
                                {"apply_seconds", apply_seconds},
                                {"nodes_reopened", applied.nodes_marked},
                                {"edges_reopened", applied.edges_marked}};
    }
    if (!args.out.empty() && result.solved()) j["out"] = args.out;
    std::cout << j.dump(2) << "\n";
  } else {
    std::cout << "scenario: " << scenario.name << " (seed " << scenario.seed << ")\n"
              << "status: " << planner::ToString(result.status)
              << (result.message == planner::ToString(result.status) ? "" : ": " + result.message)
              << "\n"
              << "library: " << lib.source << " " << lib.path << " ("
              << lib.library->num_deformations() << " deformations, " << lib.library->num_edges()
              << " edges) in " << lib.seconds << " s\n";
    if (loaded) {
      std::cout << "workspace roadmap: " << args.workspace_roadmap << " loaded in " << load_seconds
                << " s; the map applied as a change from the empty map in " << apply_seconds
                << " s (" << applied.nodes_marked << " nodes, " << applied.edges_marked
                << " edges re-opened)\n";
    }
    std::cout << "planning: " << st.seconds << " s, " << st.collision_checks
              << " collision checks, " << st.growth_rounds << " growth rounds\n"
              << "roadmap: " << st.nodes << " nodes, " << st.edges << " edges, "
              << planner.NumComponents() << " components\n";
    if (result.solved()) {
      std::cout << "path: " << st.distinct_deformations << " distinct deformations, length "
                << st.path_length << " m, " << samples.size() << " samples over "
                << (samples.empty() ? 0.0 : samples.back().t) << " s\n"
                << "quality: asked " << planner::ToString(query.quality) << ", returned "
                << planner::ToString(result.returned) << " (fewest changes of the roadmap, length "
                << "at most " << result.length_bound << " x the shortest with as few)\n";
    }
    if (validation) {
      std::cout << "validation: "
                << (validation->valid
                        ? "valid"
                        : std::string("INVALID (") + planner::ToString(validation->failed) +
                              "): " + validation->reason)
                << ", least clearance " << validation->min_clearance_m << " m (bound "
                << validation->clearance_m << " m)\n";
    }
    if (!args.out.empty() && result.solved()) std::cout << "written: " << args.out << "\n";
  }
  if (!result.solved()) {
    if (result.status == planner::PlanStatus::kNoPath) return 2;
    throw std::runtime_error(result.message);
  }
  if (validation && !validation->valid) return 3;
  return 0;
}

}  // namespace

void AddQualityOption(CLI::App& cmd, planner::PathQuality* quality) {
  cmd.add_option_function<std::string>(
         "--quality",
         [quality](const std::string& name) {
           *quality = name == "first" ? planner::PathQuality::kFirst : planner::PathQuality::kBest;
         },
         "best (default): the cheapest path of the roadmap grown so far (fewest deformation "
         "changes, then shortest), or, past half the budget or the deadline, the best found by "
         "then; first: the first valid path, for the least latency, with the fewest changes and a "
         "length within the stated bound (length_bound) of the shortest")
      ->check(CLI::IsMember({"best", "first"}));
}

void AddPlanOfflineCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlanOfflineArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plan-offline", "Solve a scenario file (library, map, roadmap, path) without the service");
  cmd->add_option("--scenario", args->scenario, "Scenario file (deploy/scenarios/*.yaml)")
      ->required();
  cmd->add_option("--library", args->library,
                  "Deformation library file (.dlib); without it a cached library for the "
                  "scenario's object is reused or built (see LibraryCacheFolder)");
  cmd->add_option("--workspace-roadmap", args->workspace_roadmap,
                  "Plan in this workspace roadmap (deformctl precompute --scenario), the map "
                  "applied to it as a change from the empty map, instead of a fresh roadmap")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", args->seed, "Random seed of the roadmap (default: the scenario's)");
  cmd->add_option("--deadline-ms", args->deadline_ms,
                  "Wall-clock bound on planning, in ms, besides the scenario's work budget");
  cmd->add_option("--clearance", args->clearance,
                  "Least distance (m) to anything occupied, replacing the scenario's clearance");
  cmd->add_flag("--validate", args->validate,
                "Check the path with the independent validator (exit 3 when it fails)");
  cmd->add_flag("--rigid", args->rigid,
                "Hold the object to its start deformation (a rigid object): shows a scenario needs "
                "deformation");
  AddQualityOption(*cmd, &args->quality);
  cmd->add_flag("--json", args->json, "Print the report as JSON");
  cmd->add_option("--out", args->out, "Write the path's samples here (.csv for CSV, else JSON)");
  cmd->callback([args, &exit_code] { exit_code = RunPlanOffline(*args); });
}

}  // namespace deformd::service
