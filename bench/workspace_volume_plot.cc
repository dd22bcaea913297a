// workspace_volume_plot: the figure of bench/workspace_volume.sh, from its summary.tsv (medians per
// volume factor): the workspace roadmap's size, its build time and the first plan's time against
// the cell's volume, log-log, with a line proportional to the volume beside the first two.
#include <CLI/CLI.hpp>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_plot.h"

namespace deformd::bench {
namespace {

// One column per header name, one value per row; "-" and unparsable cells are NaN.
std::map<std::string, std::vector<double>> ReadTable(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + " is empty");
  std::vector<std::string> names;
  std::istringstream header(line);
  for (std::string cell; std::getline(header, cell, '\t');) names.push_back(cell);
  std::map<std::string, std::vector<double>> table;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (const std::string& name : names) {
      if (!std::getline(row, cell, '\t')) cell.clear();
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      table[name].push_back(end != cell.c_str() && *end == '\0' ? v : std::nan(""));
    }
  }
  if (table["factor"].empty()) throw std::runtime_error(path + " has no rows");
  return table;
}

PlotSeries Series(const std::map<std::string, std::vector<double>>& t, const std::string& column,
                  std::string name, int color, int dashed = 0) {
  const auto it = t.find(column);
  if (it == t.end()) throw std::runtime_error("the summary has no column " + column);
  PlotSeries s{std::move(name), {}, true, dashed, color};
  const std::vector<double>& x = t.at("factor");
  for (std::size_t i = 0; i < x.size(); ++i) s.points.emplace_back(x[i], it->second[i]);
  return s;
}

// The first point of `of`, scaled in proportion to the volume factor.
PlotSeries Proportional(const PlotSeries& of, std::string name, int color) {
  PlotSeries s{std::move(name), {}, true, 2, color};
  if (of.points.empty() || !std::isfinite(of.points.front().second)) return s;
  const auto [x0, y0] = of.points.front();
  for (const auto& [x, y] : of.points) s.points.emplace_back(x, y0 * x / x0);
  return s;
}

int Run(const std::string& summary, const std::string& out) {
  const auto t = ReadTable(summary);
  PlotPanel size{"Workspace roadmap size", "cell volume (x plate-u-hole)", "MiB", true, true, {}};
  size.series.push_back(Series(t, "density_file_mib", "file, constant density", 0));
  size.series.push_back(Series(t, "density_rss_mib", "peak memory of precompute", 1));
  size.series.push_back(Series(t, "bounded_file_mib", "file, serve's 128 MiB bound", 2, 1));
  size.series.push_back(Proportional(size.series[0], "proportional to volume", 7));

  PlotPanel build{
      "Build time (precompute, no map)", "cell volume (x plate-u-hole)", "s", true, true, {}};
  build.series.push_back(Series(t, "density_build_s", "constant density", 0));
  build.series.push_back(Series(t, "bounded_build_s", "serve's 128 MiB bound", 2, 1));
  build.series.push_back(Proportional(build.series[0], "proportional to volume", 7));

  PlotPanel plan{
      "First plan on the never-seen map", "cell volume (x plate-u-hole)", "s", true, true, {}};
  plan.series.push_back(Series(t, "fresh_scaled_plan_s", "fresh roadmap", 1));
  plan.series.push_back(
      Series(t, "density_scaled_plan_s", "workspace roadmap, constant density", 0));
  plan.series.push_back(
      Series(t, "bounded_scaled_plan_s", "workspace roadmap, serve's 128 MiB bound", 2, 1));
  // A factor where no seed found a plan: the median time at which they stopped, a lower bound.
  const char* kinds[] = {"fresh", "density", "bounded"};
  const int colors[] = {1, 0, 2};
  for (int i = 0; i < 3; ++i) {
    const std::string kind = kinds[i];
    PlotSeries stopped =
        Series(t, kind + "_scaled_stopped_s", kind + ": no plan yet when stopped", colors[i], 0);
    stopped.lines = false;
    const std::vector<double>& plan_s = t.at(kind + "_scaled_plan_s");
    std::vector<std::pair<double, double>> kept;
    for (std::size_t k = 0; k < stopped.points.size(); ++k) {
      if (!std::isfinite(plan_s[k]) && std::isfinite(stopped.points[k].second)) {
        kept.push_back(stopped.points[k]);
      }
    }
    stopped.points = kept;
    if (!stopped.points.empty()) plan.series.push_back(stopped);
  }
  WritePlot(out, {size, build, plan});
  return 0;
}

}  // namespace
}  // namespace deformd::bench

int main(int argc, char** argv) {
  CLI::App app{
      "Plots bench/workspace_volume.sh's summary.tsv: size, build time and first-plan time of the "
      "workspace roadmap against the cell's volume"};
  std::string summary, out = "workspace_volume.png";
  app.add_option("--summary", summary, "summary.tsv written by bench/workspace_volume.sh")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "PNG to write (default workspace_volume.png)");
  CLI11_PARSE(app, argc, argv);
  try {
    return deformd::bench::Run(summary, out);
  } catch (const std::exception& e) {
    std::cerr << "workspace_volume_plot: " << e.what() << "\n";
    return 1;
  }
}
