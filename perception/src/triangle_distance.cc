#include "triangle_distance.h"

#include <algorithm>
#include <cmath>

#include "deformd/planner/geometry.h"

namespace deformd::perception::internal {
namespace {

using Eigen::Vector3d;

// Ericson, Real-Time Collision Detection (2005), 5.1.5: the point of triangle abc nearest p.
Vector3d ClosestPointOnTriangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                                const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // a degenerate triangle: its vertices and edges decide.
  return a + ab * (vb / denom) + ac * (vc / denom);
}

// Ericson 5.1.9: squared distance between segments p1q1 and p2q2.
double SegmentSegmentDistance2(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2,
                               const Vector3d& q2) {
  const Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  constexpr double kEps = 1e-300;
  if (a <= kEps && e <= kEps) return r.squaredNorm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p1 + d1 * s - (p2 + d2 * t)).squaredNorm();
}

double PointBoxDistance2(const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
  return (p.cwiseMax(lo).cwiseMin(hi) - p).squaredNorm();
}

}  // namespace

double TriangleBoxDistance(const Vector3d& a, const Vector3d& b, const Vector3d& c,
                           const Vector3d& lo, const Vector3d& hi) {
  const Vector3d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  if (planner::TriangleMeetsCentredBox(a - centre, b - centre, c - centre, half)) return 0.0;
  double d2 = std::min(
      {PointBoxDistance2(a, lo, hi), PointBoxDistance2(b, lo, hi), PointBoxDistance2(c, lo, hi)});
  Vector3d corners[8];
  for (int i = 0; i < 8; ++i) {
    corners[i] =
        Vector3d(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
    d2 = std::min(d2, (ClosestPointOnTriangle(corners[i], a, b, c) - corners[i]).squaredNorm());
  }
  const Vector3d* tri[3] = {&a, &b, &c};
  for (int i = 0; i < 8; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      const int j = i | (1 << axis);
      if (j == i) continue;  // each box edge once: from the corner with the axis bit clear.
      for (int k = 0; k < 3; ++k) {
        d2 = std::min(d2,
                      SegmentSegmentDistance2(*tri[k], *tri[(k + 1) % 3], corners[i], corners[j]));
      }
    }
  }
  return std::sqrt(d2);
}

}  // namespace deformd::perception::internal
