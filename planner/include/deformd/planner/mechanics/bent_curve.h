// Initial guesses for the models: a curve of the object's rest length between the held ends,
// bulged like a first buckling mode and sampled at equal arc length, so that a minimisation
// starts without stretching and on the natural branch.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace deformd::planner::internal {

struct BentCurve {
  std::vector<Eigen::Vector3d> points;    // p_O at equal arc length, points[0] = origin.
  std::vector<Eigen::Vector3d> tangents;  // unit tangents there.
};

// A curve from the origin to `end` (m) of arc length about `length`: the chord (pinned ends, zero
// tangents) or the cubic Hermite arc with unit tangents `start_tangent`, `end_tangent` scaled by
// the chord (clamped ends), plus a bump normal to the chord (the way the end tangents turn the
// arc when they do, else towards `bulge`) (sin πt when pinned,
// (1 - cos 2πt)/2 when clamped) whose size brings the length to `length`; no bump when the base
// is already that long. @pre count >= 2, length > 0.
BentCurve MakeBentCurve(const Eigen::Vector3d& end, const Eigen::Vector3d& start_tangent,
                        const Eigen::Vector3d& end_tangent, const Eigen::Vector3d& bulge,
                        double length, int count);

}  // namespace deformd::planner::internal

namespace deformd::planner::internal {

// The first-mode inflectional Euler elastica of length `length` in the x1-x3 plane whose ends,
// both on x1, are pushed to the distance `span` < length, bulging to +x3: pinned (free end
// tangents, one half wave) or clamped (tangents along x1, one full wave); d/L = 2E(k)/K(k) - 1
// gives the modulus k, and θ'' = -λ² sin θ is integrated by RK4 from the first end.
// Sampled at `count` points of equal arc length. @pre 0 < span < length, count >= 2.
BentCurve MakeElastica(double span, double length, bool clamped, int count);

}  // namespace deformd::planner::internal
