#include "deformd/planner/roadmap/planned_path.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

// Rest-to-rest trapezoid over s ∈ [0, 1] with peak speed v and acceleration a (in s units).
struct Trapezoid {
  double v = 0.0, a = 0.0, t_ramp = 0.0, duration = 0.0;

  static Trapezoid Make(double v, double a) {
    Trapezoid p;
    if (!std::isfinite(v) || !std::isfinite(a)) return p;  // nothing moves.
    p.a = a;
    if (v * v / a >= 1.0) {  // never reaches v: triangle.
      p.t_ramp = std::sqrt(1.0 / a);
      p.v = a * p.t_ramp;
      p.duration = 2.0 * p.t_ramp;
    } else {
      p.v = v;
      p.t_ramp = v / a;
      p.duration = 1.0 / v + v / a;
    }
    return p;
  }

  double S(double t) const {
    if (duration <= 0.0) return 1.0;
    t = std::clamp(t, 0.0, duration);
    const double ramp_s = 0.5 * a * t_ramp * t_ramp;
    if (t < t_ramp) return 0.5 * a * t * t;
    if (t > duration - t_ramp) {
      const double r = duration - t;
      return 1.0 - 0.5 * a * r * r;
    }
    return ramp_s + v * (t - t_ramp);
  }
};

void CheckLimits(const MotionLimits& limits, int num_m) {
  DEFORMD_REQUIRE(limits.m_velocity.size() == num_m && limits.m_acceleration.size() == num_m,
                  "motion limits: need one velocity and one acceleration limit per constraint "
                  "parameter (" +
                      std::to_string(num_m) + ")");
  DEFORMD_REQUIRE(
      !((limits.m_velocity.array() <= 0.0).any() || (limits.m_acceleration.array() <= 0.0).any() ||
        (limits.placement_velocity.array() <= 0.0).any() ||
        (limits.placement_acceleration.array() <= 0.0).any()),
      "motion limits: every velocity and acceleration limit must be > 0");
}

Trapezoid SegmentProfile(const PathSegment& seg, const MotionLimits& limits) {
  const PathState& s0 = seg.states.front();
  const PathState& s1 = seg.states.back();
  double v = std::numeric_limits<double>::infinity();
  double a = std::numeric_limits<double>::infinity();
  auto bound = [&](double delta, double vmax, double amax) {
    delta = std::abs(delta);
    if (delta <= 1e-15) return;
    v = std::min(v, vmax / delta);
    a = std::min(a, amax / delta);
  };
  if (seg.kind == PathSegment::Kind::kRigid) {
    const Eigen::Vector3d dp = s1.X_WO.translation() - s0.X_WO.translation();
    const Eigen::AngleAxisd aa(s0.X_WO.rotation().transpose() * s1.X_WO.rotation());
    const Eigen::Vector3d w = aa.angle() * aa.axis();
    for (int i = 0; i < 3; ++i) {
      bound(dp[i], limits.placement_velocity[i], limits.placement_acceleration[i]);
      bound(w[i], limits.placement_velocity[3 + i], limits.placement_acceleration[3 + i]);
    }
  } else {
    const Eigen::VectorXd dm = s1.m - s0.m;
    for (int i = 0; i < dm.size(); ++i)
      bound(dm[i], limits.m_velocity[i], limits.m_acceleration[i]);
  }
  return Trapezoid::Make(v, a);
}

// The sample of segment `seg` at fraction s.
TrajectorySample SampleSegment(const PathSegment& seg, double s, const ElasticModel& model,
                               bool with_shapes) {
  const PathState& s0 = seg.states.front();
  const PathState& s1 = seg.states.back();
  TrajectorySample out;
  Eigen::VectorXd x;
  if (seg.kind == PathSegment::Kind::kRigid) {
    out.m = s0.m;
    out.X_WO = InterpolatePlacement(s0.X_WO, s1.X_WO, s);
    x = s0.x;
  } else {
    out.m = (1.0 - s) * s0.m + s * s1.m;
    out.X_WO = s0.X_WO;
    if (with_shapes) {
      // Bracket s among the states by their position along the line of m.
      const Eigen::VectorXd dm = s1.m - s0.m;
      const double len2 = dm.squaredNorm();
      std::size_t i = 0;
      double si = 0.0, sj = 1.0;
      for (std::size_t k = 0; k + 1 < seg.states.size(); ++k) {
        const double a = len2 > 0 ? (seg.states[k].m - s0.m).dot(dm) / len2 : 0.0;
        const double b = len2 > 0 ? (seg.states[k + 1].m - s0.m).dot(dm) / len2 : 1.0;
        i = k;
        si = a;
        sj = b;
        if (s <= b) break;
      }
      const double w = sj > si ? std::clamp((s - si) / (sj - si), 0.0, 1.0) : 0.0;
      x = (1.0 - w) * seg.states[i].x + w * seg.states[i + 1].x;
    }
  }
  const GraspFrames grasp = model.ComputeGraspFrames(out.m);
  out.X_WA1 = out.X_WO * grasp.X_OA1;
  out.X_WA2 = out.X_WO * grasp.X_OA2;
  if (with_shapes) {
    const Shape shape = model.ComputeShape(x);
    out.p_WS.reserve(shape.samples.size());
    for (const auto& p : shape.samples) out.p_WS.push_back(out.X_WO * p);
  }
  return out;
}

}  // namespace

double PathDuration(const PlannedPath& path, const MotionLimits& limits) {
  if (path.empty()) return 0.0;
  CheckLimits(limits, static_cast<int>(path.front().m.size()));
  double total = 0.0;
  for (const auto& seg : path.segments) total += SegmentProfile(seg, limits).duration;
  return total;
}

std::vector<TrajectorySample> TimeParameterize(const PlannedPath& path, const ElasticModel& model,
                                               const MotionLimits& limits, double rate_hz,
                                               bool with_shapes) {
  DEFORMD_REQUIRE(rate_hz > 0.0, "trajectory sample rate must be > 0 Hz");
  std::vector<TrajectorySample> out;
  if (path.empty()) return out;
  CheckLimits(limits, model.num_constraints());
  std::vector<Trapezoid> profiles;
  std::vector<double> starts;
  double total = 0.0;
  for (const auto& seg : path.segments) {
    profiles.push_back(SegmentProfile(seg, limits));
    starts.push_back(total);
    total += profiles.back().duration;
  }
  const double dt = 1.0 / rate_hz;
  const auto count = static_cast<std::size_t>(std::floor(total / dt));
  std::size_t seg = 0;
  for (std::size_t k = 0; k <= count + 1; ++k) {
    const double t = std::min(static_cast<double>(k) * dt, total);
    while (seg + 1 < profiles.size() && t > starts[seg] + profiles[seg].duration) ++seg;
    TrajectorySample sample =
        SampleSegment(path.segments[seg], profiles[seg].S(t - starts[seg]), model, with_shapes);
    sample.t = t;
    out.push_back(std::move(sample));
    if (t >= total) break;
  }
  return out;
}

}  // namespace deformd::planner
