// Test and benchmark shapes: a plate bent into a circular arc, triangulated on a grid, standing in
// for the deformations the mechanics engineer's elastic models produce.
#pragma once

#include <cmath>

#include "deformd/planner/geometry.h"

namespace deformd::perception::testing {

// A strip of `length` x `width` (m) bent about O's y axis into an arc of `radius` (m), its middle
// at O's origin, with nu x nv grid vertices (2 (nu-1) (nv-1) triangles); samples are the vertices.
inline planner::Shape CurvedPlate(double length = 0.6, double width = 0.3, double radius = 0.8,
                                  int nu = 26, int nv = 21) {
  planner::Shape shape;
  for (int i = 0; i < nu; ++i) {
    const double angle = (static_cast<double>(i) / (nu - 1) - 0.5) * length / radius;
    for (int j = 0; j < nv; ++j) {
      const double y = (static_cast<double>(j) / (nv - 1) - 0.5) * width;
      shape.vertices.emplace_back(radius * std::sin(angle), y, radius * (1 - std::cos(angle)));
    }
  }
  for (int i = 0; i + 1 < nu; ++i) {
    for (int j = 0; j + 1 < nv; ++j) {
      const int a = i * nv + j, b = (i + 1) * nv + j;
      shape.triangles.emplace_back(a, b, b + 1);
      shape.triangles.emplace_back(a, b + 1, a + 1);
    }
  }
  shape.samples = shape.vertices;
  shape.UpdateBounds();
  return shape;
}

}  // namespace deformd::perception::testing
