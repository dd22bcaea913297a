#include "deformd/service/path_render.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/library/branch_guess.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::service {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kMargin = 36.0;  // px around each view, room for its title.

struct Rgb {
  double r, g, b;
};

// Snapshot colours run from blue (start) to red (goal), as the eye reads time along the path.
Rgb SnapshotColour(int i, int n) {
  const double a = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
  return {0.10 + 0.80 * a, 0.30 - 0.10 * a, 0.90 - 0.80 * a};
}

struct CairoSurface {
  cairo_surface_t* surface;
  cairo_t* cr;
  CairoSurface(int w, int h)
      : surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h)), cr(cairo_create(surface)) {}
  ~CairoSurface() {
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
  }
  CairoSurface(const CairoSurface&) = delete;
  CairoSurface& operator=(const CairoSurface&) = delete;
};

// One orthographic view: world axes (a, b) onto a pixel rectangle, uniform scale, b upwards.
class View {
 public:
  View(int axis_a, int axis_b, double x0, double width, double height, const Vector2d& lo,
       const Vector2d& hi)
      : a_(axis_a), b_(axis_b), x0_(x0), width_(width), height_(height) {
    const Vector2d span = (hi - lo).cwiseMax(Vector2d::Constant(1e-6));
    scale_ = std::min((width - 2 * kMargin) / span.x(), (height - 2 * kMargin) / span.y());
    centre_ = 0.5 * (lo + hi);
  }
  Vector2d Project(const Vector3d& p_W) const {
    const Vector2d q(p_W[a_], p_W[b_]);
    return {x0_ + 0.5 * width_ + scale_ * (q.x() - centre_.x()),
            0.5 * height_ + kMargin * 0.25 - scale_ * (q.y() - centre_.y())};
  }
  void Clip(cairo_t* cr) const {
    cairo_rectangle(cr, x0_ + 2, 2, width_ - 4, height_ - 4);
    cairo_clip(cr);
  }
  double x0() const { return x0_; }
  double width() const { return width_; }

 private:
  int a_, b_;
  double x0_, width_, height_;
  double scale_ = 1.0;
  Vector2d centre_;
};

// Convex hull (Andrew's monotone chain) of projected points: the outline of a projected box.
std::vector<Vector2d> Hull(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Vector2d& u, const Vector2d& v) {
    return u.x() < v.x() || (u.x() == v.x() && u.y() < v.y());
  });
  auto cross = [](const Vector2d& o, const Vector2d& u, const Vector2d& v) {
    return (u - o).x() * (v - o).y() - (u - o).y() * (v - o).x();
  };
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k > 1 ? k - 1 : k);
  return h;
}

void Polygon(cairo_t* cr, const std::vector<Vector2d>& pts) {
  if (pts.empty()) return;
  cairo_move_to(cr, pts[0].x(), pts[0].y());
  for (std::size_t i = 1; i < pts.size(); ++i) cairo_line_to(cr, pts[i].x(), pts[i].y());
  cairo_close_path(cr);
}

// A snapshot's shape in W: triangles when the model gives them, else points.
struct WorldShape {
  std::vector<Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Vector3d> points;
};

void DrawObstacles(cairo_t* cr, const View& view, const perception::Scene& scene) {
  for (const perception::BoxObstacle& box : scene.boxes) {
    std::vector<Vector2d> corners;
    for (int i = 0; i < 8; ++i) {
      const Vector3d c(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
      corners.push_back(view.Project(box.X_WB * c.cwiseProduct(box.size)));
    }
    Polygon(cr, Hull(corners));
    cairo_set_source_rgba(cr, 0.35, 0.35, 0.35, 0.22);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, 0.2, 0.2, 0.2, 0.8);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
  for (const perception::MeshObstacle& mesh : scene.meshes) {
    if (!mesh.mesh) continue;
    for (const Eigen::Vector3i& t : mesh.mesh->triangles) {
      Polygon(cr, {view.Project(mesh.X_WM * mesh.mesh->vertices[t[0]]),
                   view.Project(mesh.X_WM * mesh.mesh->vertices[t[1]]),
                   view.Project(mesh.X_WM * mesh.mesh->vertices[t[2]])});
      cairo_set_source_rgba(cr, 0.35, 0.35, 0.35, 0.12);
      cairo_fill(cr);
    }
  }
}

void DrawShape(cairo_t* cr, const View& view, const WorldShape& shape, const Rgb& c) {
  cairo_set_line_width(cr, 0.6);
  for (const Eigen::Vector3i& t : shape.triangles) {
    Polygon(cr, {view.Project(shape.vertices[t[0]]), view.Project(shape.vertices[t[1]]),
                 view.Project(shape.vertices[t[2]])});
    cairo_set_source_rgba(cr, c.r, c.g, c.b, 0.25);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, c.r, c.g, c.b, 0.5);
    cairo_stroke(cr);
  }
  cairo_set_source_rgba(cr, c.r, c.g, c.b, 0.9);
  for (const Vector3d& p : shape.points) {
    const Vector2d q = view.Project(p);
    cairo_arc(cr, q.x(), q.y(), 1.6, 0, 2 * M_PI);
    cairo_fill(cr);
  }
}

}  // namespace

RenderReport RenderPath(const RenderScene& scene, const RenderOptions& options,
                        const std::string& png_path) {
  if (options.width < 200 || options.width > 8000 || options.height < 200 ||
      options.height > 8000) {
    throw std::runtime_error("the image must be 200 to 8000 pixels wide and high, got " +
                             std::to_string(options.width) + " x " +
                             std::to_string(options.height));
  }
  if (options.snapshots < 1 || options.snapshots > 100) {
    throw std::runtime_error("snapshots must be between 1 and 100, got " +
                             std::to_string(options.snapshots));
  }
  const auto& samples = scene.samples;
  if (samples.empty()) throw std::runtime_error("the path has no samples to draw");
  RenderReport report;
  report.shapes_from_samples =
      std::all_of(samples.begin(), samples.end(), [](const auto& s) { return !s.p_WS.empty(); });
  if (!report.shapes_from_samples) {
    if (!scene.model) {
      throw std::runtime_error(
          "the path's samples hold no shape points; give the scenario (--scenario FILE) so the "
          "shapes can be rebuilt from its object");
    }
    const auto expected = static_cast<Eigen::Index>(scene.model->constraint_parameters().size());
    if (samples.front().m.size() != expected) {
      throw std::runtime_error("the path has " + std::to_string(samples.front().m.size()) +
                               " constraint values per sample, but the scenario's object (" +
                               std::string(scene.model->type()) + ") takes " +
                               std::to_string(expected));
    }
  }

  // Snapshots evenly spread in time, the first and last included.
  std::vector<std::size_t> picks;
  const int n = std::min<int>(options.snapshots, static_cast<int>(samples.size()));
  for (int i = 0; i < n; ++i) {
    const double t = n > 1
                         ? samples.front().t + (samples.back().t - samples.front().t) * i / (n - 1)
                         : samples.front().t;
    const auto it = std::lower_bound(samples.begin(), samples.end(), t,
                                     [](const auto& s, double v) { return s.t < v; });
    picks.push_back(std::min<std::size_t>(it - samples.begin(), samples.size() - 1));
  }
  picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
  std::vector<WorldShape> shapes;
  std::optional<planner::EquilibriumSolver> solver;
  if (!report.shapes_from_samples) solver.emplace(*scene.model);
  Eigen::VectorXd x;
  for (std::size_t k : picks) {
    const planner::TrajectorySample& s = samples[k];
    WorldShape w;
    if (report.shapes_from_samples) {
      w.points = s.p_WS;
    } else {
      // Cold from the initial guess of the sample's branch (a plate bowed up or down), or, when
      // the sample names none, from the model's own (which picks the buckled branch); a warm
      // start from the flat start could stay on the flat, unstable equilibrium. Warm only when
      // cold fails.
      const bool branch_known = s.branch >= 0 && s.branch < scene.model->num_branches();
      planner::EquilibriumResult r =
          branch_known ? solver->Solve(s.m, planner::BranchGuess(*scene.model, s.m, s.branch))
                       : solver->SolveCold(s.m);
      if (!(r.converged() && r.stable) && x.size() > 0) {
        planner::EquilibriumResult warm = solver->Solve(s.m, x);
        if (warm.converged() && warm.stable) r = std::move(warm);
      }
      if (!r.converged()) ++report.unconverged;
      x = r.x;
      const planner::Shape shape = scene.model->ComputeShape(r.x);
      for (const Vector3d& v : shape.vertices) w.vertices.push_back(s.X_WO * v);
      w.triangles = shape.triangles;
      if (w.triangles.empty()) {
        for (const Vector3d& p : shape.samples) w.points.push_back(s.X_WO * p);
      }
    }
    shapes.push_back(std::move(w));
  }
  report.snapshots = static_cast<int>(shapes.size());

  // Bounds: the workspace when given, else everything the path covers; 5% more on each side.
  planner::Box3 bounds;
  if (scene.workspace && !scene.workspace->isEmpty()) {
    bounds = *scene.workspace;
  } else {
    for (const auto& s : samples) {
      bounds.extend(s.X_WO.translation());
      bounds.extend(s.X_WA1.translation());
      bounds.extend(s.X_WA2.translation());
    }
    for (const WorldShape& w : shapes) {
      for (const Vector3d& v : w.vertices) bounds.extend(v);
      for (const Vector3d& p : w.points) bounds.extend(p);
    }
  }
  const Vector3d pad = 0.05 * bounds.sizes().cwiseMax(Vector3d::Constant(0.02));
  const Vector3d lo = bounds.min() - pad, hi = bounds.max() + pad;

  CairoSurface canvas(options.width, options.height);
  cairo_t* cr = canvas.cr;
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double half = options.width / 2.0;
  const std::array<View, 2> views = {
      View(0, 1, 0.0, half, options.height, {lo.x(), lo.y()}, {hi.x(), hi.y()}),
      View(0, 2, half, half, options.height, {lo.x(), lo.z()}, {hi.x(), hi.z()})};
  const std::array<const char*, 2> titles = {"top view (x right, y up)",
                                             "side view (x right, z up)"};
  for (int v = 0; v < 2; ++v) {
    const View& view = views[v];
    cairo_save(cr);
    view.Clip(cr);
    if (scene.obstacles) DrawObstacles(cr, view, *scene.obstacles);
    if (scene.workspace && !scene.workspace->isEmpty()) {
      const double dash = 4.0;
      cairo_set_dash(cr, &dash, 1, 0);
      std::vector<Vector2d> corners;
      for (int i = 0; i < 8; ++i) {
        corners.push_back(
            view.Project(scene.workspace->corner(static_cast<planner::Box3::CornerType>(i))));
      }
      Polygon(cr, Hull(corners));
      cairo_set_source_rgb(cr, 0.3, 0.5, 0.3);
      cairo_set_line_width(cr, 1.0);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0);
    }
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      DrawShape(cr, view, shapes[i], SnapshotColour(static_cast<int>(i), report.snapshots));
    }
    // The object origin's trace, and the grasp frames at each snapshot.
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Vector2d q = view.Project(samples[i].X_WO.translation());
      i == 0 ? cairo_move_to(cr, q.x(), q.y()) : cairo_line_to(cr, q.x(), q.y());
    }
    cairo_stroke(cr);
    for (std::size_t i = 0; i < picks.size(); ++i) {
      const Rgb c = SnapshotColour(static_cast<int>(i), report.snapshots);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      for (const planner::Pose* X : {&samples[picks[i]].X_WA1, &samples[picks[i]].X_WA2}) {
        const Vector2d q = view.Project(X->translation());
        cairo_arc(cr, q.x(), q.y(), 3.0, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 14.0);
    cairo_move_to(cr, view.x0() + 10, 20);
    cairo_show_text(cr, titles[v]);
  }
  // The seam between the views.
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_move_to(cr, half, 0);
  cairo_line_to(cr, half, options.height);
  cairo_stroke(cr);

  cairo_surface_flush(canvas.surface);
  const cairo_status_t status = cairo_surface_write_to_png(canvas.surface, png_path.c_str());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw std::runtime_error("cannot write the PNG to " + png_path + ": " +
                             cairo_status_to_string(status));
  }
  return report;
}

}  // namespace deformd::service
