// deformctl render: draw a path (a deformctl watch capture, or plan-offline --out JSON/CSV) as a
// PNG with a top and a side view, the scenario's obstacles and snapshots of the object (Fig. 6).
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/service/cli.h"
#include "deformd/service/path_render.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/trajectory_capture.h"

namespace deformd::service {
namespace {

struct RenderArgs {
  std::string path;
  std::string scenario;
  std::string out;
  std::uint64_t trajectory_id = 0;
  RenderOptions options;
  bool json = false;
};

int RunRender(const RenderArgs& a) {
  if (a.out.size() < 4 || a.out.compare(a.out.size() - 4, 4, ".png") != 0) {
    throw std::runtime_error("--out must name a .png file, got '" + a.out + "'");
  }
  const PathFile path = ReadPathFile(a.path, a.trajectory_id);
  std::optional<Scenario> scenario;
  RenderScene scene;
  scene.samples = path.samples;
  if (!a.scenario.empty()) {
    scenario = LoadScenario(a.scenario);
    scene.obstacles = &scenario->obstacles;
    scene.workspace = scenario->bounds.workspace;
    scene.model = planner::MakeModel(scenario->object);
  }
  const RenderReport report = RenderPath(scene, a.options, a.out);
  if (a.json) {
    std::cout << nlohmann::json{{"out", a.out},
                                {"width", a.options.width},
                                {"height", a.options.height},
                                {"samples", path.samples.size()},
                                {"snapshots", report.snapshots},
                                {"shapes_from_samples", report.shapes_from_samples},
                                {"unconverged_snapshots", report.unconverged}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "rendered " << path.samples.size() << " samples, " << report.snapshots
              << " snapshots (shapes "
              << (report.shapes_from_samples ? "from the samples" : "rebuilt from the object")
              << "), " << a.options.width << " x " << a.options.height << " px: " << a.out << "\n";
    if (report.unconverged > 0) {
      std::cerr << "deformctl: warning: " << report.unconverged
                << " snapshot equilibria did not converge; drawn from the last iterate\n";
    }
  }
  return 0;
}

}  // namespace

void AddRenderCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render",
      "Draw a path as a PNG: a top and a side view with the obstacles and snapshots of the object "
      "(like the paper's Fig. 6)");
  cmd->add_option(
         "--path", a->path,
         "The path: a 'deformctl watch --out' capture, or a 'deformctl plan-offline --out' "
         "JSON or CSV file")
      ->required();
  cmd->add_option("--scenario", a->scenario,
                  "Scenario file (deploy/scenarios/*.yaml): its obstacles and workspace are drawn, "
                  "and its object rebuilds the shapes when the path holds no shape points");
  cmd->add_option("--out", a->out, "The PNG file to write")->required();
  cmd->add_option("--trajectory", a->trajectory_id,
                  "With a watch capture: the trajectory id to draw (default: the last one with "
                  "samples)");
  cmd->add_option("--width", a->options.width, "Image width in pixels, 200-8000 (default 1400)");
  cmd->add_option("--height", a->options.height, "Image height in pixels, 200-8000 (default 700)");
  cmd->add_option("--snapshots", a->options.snapshots,
                  "Object shapes drawn along the path, 1-100 (default 8)");
  cmd->add_flag("--json", a->json, "Print the report as JSON");
  cmd->callback([a, &exit_code] { exit_code = RunRender(*a); });
}

}  // namespace deformd::service
