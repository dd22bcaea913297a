#include "deformd/planner/mechanics/bent_curve.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace deformd::planner::internal {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kFine = 128;  // polyline segments for lengths and resampling.

// Regula falsi (Illinois) for the bump amplitude at which `curve_length(amplitude)` is `length`;
// 0 when the curve without a bump is no shorter.
template <typename Length>
double AmplitudeForLength(const Length& curve_length, double length) {
  double amplitude = 0.0;
  double lo = 0.0, f_lo = curve_length(0.0) - length;
  if (f_lo < 0.0) {
    double hi = length, f_hi = curve_length(hi) - length;
    int side = 0;
    for (int i = 0; i < 30 && hi - lo > 1e-7 * length; ++i) {
      amplitude = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
      const double f = curve_length(amplitude) - length;
      if (std::abs(f) < 1e-7 * length) break;
      if (f < 0.0) {
        lo = amplitude;
        f_lo = f;
        if (side == -1) f_hi *= 0.5;
        side = -1;
      } else {
        hi = amplitude;
        f_hi = f;
        if (side == 1) f_lo *= 0.5;
        side = 1;
      }
    }
  }
  return amplitude;
}

// `count` points at equal arc length along the polyline `fine` (`arc`: its length to each point),
// each with the direction of the polyline there (`axis` where it does not move).
BentCurve ResampleAtEqualArcLength(const std::vector<Eigen::Vector3d>& fine,
                                   const std::vector<double>& arc, int count,
                                   const Eigen::Vector3d& axis) {
  BentCurve curve;
  curve.points.reserve(static_cast<std::size_t>(count));
  curve.tangents.reserve(static_cast<std::size_t>(count));
  int segment = 0;
  for (int j = 0; j < count; ++j) {
    const double s = arc[kFine] * j / (count - 1);
    while (segment + 1 < kFine && arc[segment + 1] < s) ++segment;
    const double span = arc[segment + 1] - arc[segment];
    const double f = span > 0.0 ? std::clamp((s - arc[segment]) / span, 0.0, 1.0) : 0.0;
    curve.points.push_back(fine[segment] + f * (fine[segment + 1] - fine[segment]));
    Eigen::Vector3d tangent = fine[segment + 1] - fine[segment];
    curve.tangents.push_back(tangent.norm() > 0.0 ? Eigen::Vector3d(tangent.normalized()) : axis);
  }
  return curve;
}

}  // namespace

BentCurve MakeBentCurve(const Eigen::Vector3d& end, const Eigen::Vector3d& start_tangent,
                        const Eigen::Vector3d& end_tangent, const Eigen::Vector3d& bulge,
                        double length, int count) {
  const bool clamped = start_tangent.squaredNorm() > 0.0;
  const double chord = end.norm();
  const Eigen::Vector3d axis =
      chord > 1e-12 * length ? Eigen::Vector3d(end / chord) : Eigen::Vector3d(start_tangent);
  // Bulge the way the end tangents already turn the arc, else towards `bulge`.
  Eigen::Vector3d turn = start_tangent - end_tangent;
  turn -= turn.dot(axis) * axis;
  Eigen::Vector3d normal =
      clamped && turn.norm() > 0.1 ? turn : Eigen::Vector3d(bulge - bulge.dot(axis) * axis);
  if (normal.norm() < 1e-6) normal = axis.unitOrthogonal();
  normal.normalize();
  const double scale = std::max(chord, 1e-3 * length);
  // The curve at t is base(t) + amplitude·bump(t)·normal.
  auto base = [&](double t, double* bump) -> Eigen::Vector3d {
    if (clamped) {
      const double h10 = t * t * t - 2 * t * t + t, h01 = -2 * t * t * t + 3 * t * t,
                   h11 = t * t * t - t * t;
      *bump = 0.5 * (1.0 - std::cos(2.0 * kPi * t));
      return h10 * scale * start_tangent + h01 * end + h11 * scale * end_tangent;
    }
    *bump = std::sin(kPi * t);
    return t * end;
  };
  auto point = [&](double t, double amplitude) -> Eigen::Vector3d {
    double bump = 0.0;
    const Eigen::Vector3d p = base(t, &bump);
    return p + amplitude * bump * normal;
  };
  // The length's polyline points, apart from the amplitude, once for every amplitude tried.
  constexpr int kCoarse = kFine / 4;
  Eigen::Vector3d coarse[kCoarse + 1];
  double coarse_bump[kCoarse + 1];
  for (int i = 0; i <= kCoarse; ++i) {
    coarse[i] = base(i == 0 ? 0.0 : static_cast<double>(i) / kCoarse, &coarse_bump[i]);
  }
  auto curve_length = [&](double amplitude) {
    double total = 0.0;
    Eigen::Vector3d previous = coarse[0] + amplitude * coarse_bump[0] * normal;
    for (int i = 1; i <= kCoarse; ++i) {
      const Eigen::Vector3d here = coarse[i] + amplitude * coarse_bump[i] * normal;
      total += (here - previous).norm();
      previous = here;
    }
    return total;
  };
  const double amplitude = AmplitudeForLength(curve_length, length);
  // Resample the fine polyline at equal arc length.
  std::vector<Eigen::Vector3d> fine(kFine + 1);
  std::vector<double> arc(kFine + 1, 0.0);
  for (int i = 0; i <= kFine; ++i) {
    fine[i] = point(static_cast<double>(i) / kFine, amplitude);
    if (i > 0) arc[i] = arc[i - 1] + (fine[i] - fine[i - 1]).norm();
  }
  BentCurve curve = ResampleAtEqualArcLength(fine, arc, count, axis);
  if (clamped) {
    curve.tangents.front() = start_tangent;
    curve.tangents.back() = end_tangent;
  }
  curve.points.front().setZero();
  curve.points.back() = end;
  return curve;
}

}  // namespace deformd::planner::internal

namespace deformd::planner::internal {

BentCurve MakeElastica(double span, double length, bool clamped, int count) {
  // Newton's method on r(k) = 2E/K - 1 - d/L (decreasing in k), from the small-amplitude
  // r ≈ 1 - k², kept inside a bracket that bisection shrinks where a step leaves it: a few
  // iterations where bisection took 60 (two elliptic integrals each, a third of a cold guess).
  const double ratio = span / length;
  double lo = 0.0, hi = 0.9999999;
  double k = std::clamp(std::sqrt(std::max(0.0, 1.0 - ratio)), 1e-3, hi);
  double K = std::comp_ellint_1(k);
  for (int i = 0; i < 60; ++i) {
    const double E = std::comp_ellint_2(k);
    const double r = 2.0 * E / K - 1.0 - ratio;
    (r > 0.0 ? lo : hi) = k;
    const double dE = (E - K) / k, dK = (E - (1.0 - k * k) * K) / (k * (1.0 - k * k));
    const double slope = 2.0 * (dE * K - E * dK) / (K * K);
    double next = k - r / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const bool done = std::abs(next - k) <= 1e-14 || hi - lo <= 1e-14;
    k = next;
    K = std::comp_ellint_1(k);
    if (done) break;
  }
  const double lambda = (clamped ? 4.0 : 2.0) * K / length;
  // State (θ, θ', x1, x3); pinned: θ(0) = 2 asin k, θ'(0) = 0; clamped: θ(0) = 0, θ'(0) = 2kλ.
  Eigen::Vector4d y = clamped ? Eigen::Vector4d(0.0, 2.0 * k * lambda, 0.0, 0.0)
                              : Eigen::Vector4d(2.0 * std::asin(k), 0.0, 0.0, 0.0);
  auto rate = [lambda](const Eigen::Vector4d& v) {
    return Eigen::Vector4d(v[1], -lambda * lambda * std::sin(v[0]), std::cos(v[0]), std::sin(v[0]));
  };
  BentCurve curve;
  // About 100 RK4 steps over the length: λh ≤ 0.15 for the moduli of interest, errors far below
  // what a minimisation starting here notices.
  const int substeps = std::max(1, (96 + count - 2) / std::max(1, count - 1));
  const double h = length / ((count - 1) * substeps);
  for (int j = 0; j < count; ++j) {
    curve.points.emplace_back(y[2], 0.0, y[3]);
    curve.tangents.emplace_back(std::cos(y[0]), 0.0, std::sin(y[0]));
    if (j + 1 == count) break;
    for (int s = 0; s < substeps; ++s) {
      const Eigen::Vector4d k1 = rate(y), k2 = rate(y + 0.5 * h * k1), k3 = rate(y + 0.5 * h * k2),
                            k4 = rate(y + h * k3);
      y += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  // Remove the integration error at the far end: scale x1 onto the span.
  const double reached = curve.points.back().x();
  for (auto& p : curve.points) p.x() *= span / reached;
  curve.points.back() = Eigen::Vector3d(span, 0.0, 0.0);
  return curve;
}

}  // namespace deformd::planner::internal
