#include "bench_plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace deformd::bench {
namespace {

constexpr int kPanelWidth = 640, kHeight = 480;
constexpr double kLeft = 80, kRight = 20, kTop = 40, kBottom = 60;

struct Rgb {
  double r, g, b;
};
constexpr Rgb kPalette[] = {{0.12, 0.47, 0.71}, {0.84, 0.15, 0.16}, {0.17, 0.63, 0.17},
                            {1.00, 0.50, 0.05}, {0.58, 0.40, 0.74}, {0.55, 0.34, 0.29},
                            {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}};

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double Map(double v, double a, double b) const {  // to pixels between a and b.
    const double f = log ? (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo))
                         : (v - lo) / (hi - lo);
    return a + f * (b - a);
  }
};

Axis MakeAxis(std::vector<double> v, bool log) {
  Axis a;
  a.log = log;
  v.erase(std::remove_if(v.begin(), v.end(),
                         [&](double x) { return !std::isfinite(x) || (log && x <= 0); }),
          v.end());
  if (v.empty()) v = {1.0};
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  if (log) {
    a.lo = std::pow(10.0, std::floor(std::log10(*mn)));
    a.hi = std::pow(10.0, std::ceil(std::log10(*mx)));
    if (a.hi <= a.lo) a.hi = a.lo * 10;
  } else {
    a.lo = std::min(0.0, *mn);
    a.hi = *mx > a.lo ? *mx * 1.05 : a.lo + 1.0;
  }
  return a;
}

std::vector<double> Ticks(const Axis& a) {
  std::vector<double> t;
  if (a.log) {
    const bool few = a.hi / a.lo <= 100.0;  // two decades or less: label 2 and 5 as well.
    for (double v = a.lo; v <= a.hi * 1.0001; v *= 10) {
      t.push_back(v);
      if (few && v * 2 <= a.hi) t.push_back(v * 2);
      if (few && v * 5 <= a.hi) t.push_back(v * 5);
    }
  } else {
    const double span = a.hi - a.lo;
    const double step = std::pow(10.0, std::floor(std::log10(span / 5)));
    const double nice = span / step > 25 ? 5 * step : span / step > 10 ? 2 * step : step;
    for (double v = std::ceil(a.lo / nice) * nice; v <= a.hi; v += nice) t.push_back(v);
  }
  return t;
}

void Text(cairo_t* cr, double x, double y, const std::string& s, double align) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - align * e.width, y);
  cairo_show_text(cr, s.c_str());
}

// 0 solid, 1 dashed, 2 dotted.
void SetDash(cairo_t* cr, int style) {
  static const double kDash[] = {6.0, 4.0}, kDot[] = {1.5, 3.0};
  if (style != 0) cairo_set_dash(cr, style == 2 ? kDot : kDash, 2, 0);
}

void DrawPanel(cairo_t* cr, const PlotPanel& p, double x0) {
  std::vector<double> xs, ys;
  for (const auto& s : p.series) {
    for (const auto& [x, y] : s.points) {
      xs.push_back(x);
      ys.push_back(y);
    }
  }
  const Axis ax = MakeAxis(xs, p.log_x), ay = MakeAxis(ys, p.log_y);
  const double l = x0 + kLeft, r = x0 + kPanelWidth - kRight, t = kTop, b = kHeight - kBottom;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, l, t, r - l, b - t);
  cairo_stroke(cr);
  cairo_set_font_size(cr, 11);
  char buf[32];
  for (double v : Ticks(ax)) {
    const double px = ax.Map(v, l, r);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_move_to(cr, px, t);
    cairo_line_to(cr, px, b);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    std::snprintf(buf, sizeof buf, "%g", v);
    Text(cr, px, b + 16, buf, 0.5);
  }
  for (double v : Ticks(ay)) {
    const double py = ay.Map(v, b, t);
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_move_to(cr, l, py);
    cairo_line_to(cr, r, py);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    std::snprintf(buf, sizeof buf, "%g", v);
    Text(cr, l - 6, py + 4, buf, 1.0);
  }
  cairo_set_font_size(cr, 14);
  Text(cr, (l + r) / 2, t - 14, p.title, 0.5);
  cairo_set_font_size(cr, 12);
  Text(cr, (l + r) / 2, b + 40, p.x_label, 0.5);
  cairo_save(cr);
  cairo_move_to(cr, x0 + 22, (t + b) / 2);
  cairo_rotate(cr, -M_PI / 2);
  cairo_text_extents_t e;
  cairo_text_extents(cr, p.y_label.c_str(), &e);
  cairo_rel_move_to(cr, -e.width / 2, 0);
  cairo_show_text(cr, p.y_label.c_str());
  cairo_restore(cr);

  double legend_y = t + 16;
  for (const auto& s : p.series) {
    const Rgb c = kPalette[static_cast<std::size_t>(s.color) % std::size(kPalette)];
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, 2.0);
    SetDash(cr, s.dashed);
    bool first = true;
    for (const auto& [x, y] : s.points) {
      if ((p.log_x && x <= 0) || (p.log_y && y <= 0) || !std::isfinite(y)) continue;
      const double px = ax.Map(x, l, r), py = ay.Map(y, b, t);
      if (s.lines) {
        if (first)
          cairo_move_to(cr, px, py);
        else
          cairo_line_to(cr, px, py);
      }
      first = false;
    }
    if (s.lines) cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    for (const auto& [x, y] : s.points) {
      if ((p.log_x && x <= 0) || (p.log_y && y <= 0) || !std::isfinite(y)) continue;
      cairo_arc(cr, ax.Map(x, l, r), ay.Map(y, b, t), 3.0, 0, 2 * M_PI);
      cairo_fill(cr);
    }
    SetDash(cr, s.dashed);
    cairo_move_to(cr, l + 10, legend_y - 4);
    cairo_line_to(cr, l + 30, legend_y - 4);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_font_size(cr, 11);
    Text(cr, l + 36, legend_y, s.name, 0.0);
    legend_y += 15;
  }
}

}  // namespace

void WritePlot(const std::string& path, const std::vector<PlotPanel>& panels) {
  const int width = kPanelWidth * static_cast<int>(std::max<std::size_t>(1, panels.size()));
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, kHeight);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  for (std::size_t i = 0; i < panels.size(); ++i) DrawPanel(cr, panels[i], i * kPanelWidth);
  cairo_destroy(cr);
  const cairo_status_t status = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("cannot write the plot to " + path + ": " +
                             cairo_status_to_string(status));
  }
}

}  // namespace deformd::bench
