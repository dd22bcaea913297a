// The paper's Fig. 6 (§5.1) for unit tests: two low, shallow rooms separated by a wall whose only
// opening is a U-shaped band around the profile of the plate bent to d = 0.38 m, walls all round.
// The rooms are 0.36 m deep and 0.2 m high, so the flat 0.5 m plate can neither turn its length
// through the wall nor fit through the band: it has to bend (deploy/scenarios/plate-u-hole.yaml
// holds the same geometry for the service).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner::testing {

struct UHoleGeometry {
  Box3 workspace{Eigen::Vector3d(-0.35, -0.37, 0.0), Eigen::Vector3d(0.35, 0.37, 0.2)};
  double wall_half_thickness = 0.01;
  double band = 0.03;                 // m, half width of the U-shaped opening around the profile.
  double column = 0.01;               // m, width of the wall's columns.
  Eigen::Vector2d foot{-0.19, 0.03};  // (x, z) of the profile's first point in W.
};

// Distance from (x, z) to the polyline `profile` (x, z points).
inline double DistanceToProfile(const std::vector<Eigen::Vector2d>& profile,
                                const Eigen::Vector2d& p) {
  double best = 1e9;
  for (std::size_t i = 0; i + 1 < profile.size(); ++i) {
    const Eigen::Vector2d a = profile[i], ab = profile[i + 1] - profile[i];
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

// The wall (columns of boxes leaving free the points within `band` of the profile) and the six
// walls around the workspace. `profile` holds (x, z) in W.
inline std::vector<Box3> UHoleBoxes(const std::vector<Eigen::Vector2d>& profile,
                                    const UHoleGeometry& g = {}) {
  std::vector<Box3> boxes;
  const Box3& w = g.workspace;
  const double t = 0.01;
  boxes.emplace_back(Eigen::Vector3d(w.min().x() - t, w.min().y() - t, w.min().z() - t),
                     Eigen::Vector3d(w.max().x() + t, w.max().y() + t, w.min().z()));  // floor
  boxes.emplace_back(
      Eigen::Vector3d(w.min().x() - t, w.min().y() - t, w.max().z()),
      Eigen::Vector3d(w.max().x() + t, w.max().y() + t, w.max().z() + t));  // ceiling
  boxes.emplace_back(Eigen::Vector3d(w.min().x() - t, w.min().y() - t, w.min().z()),
                     Eigen::Vector3d(w.min().x(), w.max().y() + t, w.max().z()));
  boxes.emplace_back(Eigen::Vector3d(w.max().x(), w.min().y() - t, w.min().z()),
                     Eigen::Vector3d(w.max().x() + t, w.max().y() + t, w.max().z()));
  boxes.emplace_back(Eigen::Vector3d(w.min().x(), w.min().y() - t, w.min().z()),
                     Eigen::Vector3d(w.max().x(), w.min().y(), w.max().z()));
  boxes.emplace_back(Eigen::Vector3d(w.min().x(), w.max().y(), w.min().z()),
                     Eigen::Vector3d(w.max().x(), w.max().y() + t, w.max().z()));
  const double y0 = -g.wall_half_thickness, y1 = g.wall_half_thickness;
  for (double x0 = w.min().x(); x0 < w.max().x() - 1e-9; x0 += g.column) {
    const double x1 = std::min(x0 + g.column, w.max().x());
    // The free interval of this column: every z within `band` of the profile at some x in it.
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i <= 4; ++i) {
      const double x = x0 + (x1 - x0) * i / 4.0;
      for (double z = w.min().z(); z <= w.max().z() + 1e-9; z += 0.001) {
        if (DistanceToProfile(profile, Eigen::Vector2d(x, z)) <= g.band) {
          lo = std::min(lo, z);
          hi = std::max(hi, z);
        }
      }
    }
    if (lo > hi) {
      boxes.emplace_back(Eigen::Vector3d(x0, y0, w.min().z()),
                         Eigen::Vector3d(x1, y1, w.max().z()));
      continue;
    }
    if (lo > w.min().z()) {
      boxes.emplace_back(Eigen::Vector3d(x0, y0, w.min().z()), Eigen::Vector3d(x1, y1, lo));
    }
    if (hi < w.max().z()) {
      boxes.emplace_back(Eigen::Vector3d(x0, y0, hi), Eigen::Vector3d(x1, y1, w.max().z()));
    }
  }
  return boxes;
}

}  // namespace deformd::planner::testing
