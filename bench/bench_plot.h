// A PNG of the scenario benchmark's figures (cairo): panels of time against map change and against
// roadmap size, each a set of named series on log or linear axes.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace deformd::bench {

struct PlotSeries {
  std::string name;
  std::vector<std::pair<double, double>> points;  // (x, y); points with y <= 0 on a log axis skip.
  bool lines = true;                              // join the points, else markers only.
  int dashed = 0;                                 // 0 solid, 1 dashed, 2 dotted.
  int color = 0;                                  // index into a fixed palette.
};

struct PlotPanel {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = true;
  std::vector<PlotSeries> series;
};

// Writes the panels side by side into a PNG of width 640 per panel and height 480.
// @throws std::runtime_error when cairo cannot write `path`.
void WritePlot(const std::string& path, const std::vector<PlotPanel>& panels);

}  // namespace deformd::bench
