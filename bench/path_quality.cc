#include "path_quality.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

#include "deformd/planner/roadmap/placement.h"

namespace deformd::bench {
namespace {

// Keys no roadmap and no OMPL run uses: every walked shape is new to a checker's cache.
std::atomic<std::uint64_t> next_key{std::uint64_t{3} << 61};

bool Fine(const planner::EquilibriumResult& r) {
  return r.converged() && r.stable && r.admissible();
}

double StrainRatio(const planner::StrainReport& s) {
  double ratio = 0.0;
  if (s.stretch_limit > 0.0) ratio = std::max(ratio, s.max_stretch / s.stretch_limit);
  if (s.curvature_limit > 0.0) ratio = std::max(ratio, s.max_curvature / s.curvature_limit);
  return ratio;
}

planner::Pose PoseAt(const PathMotion& mo, double t) {
  if (!mo.rpy_linear) return planner::InterpolatePlacement(mo.X_a, mo.X_b, t);
  return planner::PoseFromXyzRpy((1.0 - t) * mo.xyz_a + t * mo.xyz_b,
                                 (1.0 - t) * mo.rpy_a + t * mo.rpy_b);
}

// d_d of §4.3: the largest distance between corresponding surface samples, in O.
double ShapeDistance(const planner::Shape& a, const planner::Shape& b) {
  double d = 0.0;
  const std::size_t n = std::min(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < n; ++i) d = std::max(d, (a.samples[i] - b.samples[i]).norm());
  return d;
}

// The stable, admissible equilibrium at m whose placed samples lie nearest the previous state's,
// among those solved from: the previous state (continuation), the planner's own state at the
// motion's end when given, a cold start, and each of the model's branch guesses (a warm start can
// land on the unstable flat branch of a compressed plate, and from a flat plate both buckling
// branches are continuations: the planner's state says which one it took). The result is not
// Fine when none is.
planner::EquilibriumResult SolveNear(planner::EquilibriumSolver& solver,
                                     const planner::ElasticModel& model, const Eigen::VectorXd& m,
                                     const Eigen::VectorXd& x_prev, const Eigen::VectorXd* guide,
                                     const planner::Pose& X_WO,
                                     const std::vector<Eigen::Vector3d>& p_prev) {
  planner::EquilibriumResult best_r;
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](planner::EquilibriumResult e) {
    if (!Fine(e)) return;
    const planner::Shape s = model.ComputeShape(e.x);
    double moved = 0.0;
    for (std::size_t k = 0; k < s.samples.size() && k < p_prev.size(); ++k) {
      moved = std::max(moved, (X_WO * s.samples[k] - p_prev[k]).norm());
    }
    if (moved < best) {
      best = moved;
      best_r = std::move(e);
    }
  };
  consider(solver.Solve(m, x_prev));
  if (guide != nullptr) consider(solver.Solve(m, *guide));
  if (Fine(best_r)) return best_r;
  consider(solver.SolveCold(m));
  for (int b = 0; b < model.num_branches(); ++b) {
    consider(solver.Solve(m, model.BranchInitialGuess(m, b)));
  }
  return best_r;
}

}  // namespace

PathQuality MeasurePath(const std::vector<PathMotion>& motions, const Eigen::VectorXd& x_start,
                        const planner::ElasticModel& model,
                        const planner::SolverOptions& solver_opt,
                        const planner::CollisionChecker& checker, const planner::Box3& workspace,
                        const PathQualityOptions& options) {
  PathQuality q;
  q.checked = true;
  q.motions = motions.size();
  q.clearance_searched = options.clearance_search;
  if (motions.empty()) {
    q.reason = "empty path";
    return q;
  }

  // Distinct constraint values among the motions' ends (relative to each parameter's range).
  {
    const auto& params = model.constraint_parameters();
    std::vector<Eigen::VectorXd> seen;
    auto add = [&](const Eigen::VectorXd& m) {
      for (const auto& s : seen) {
        bool same = true;
        for (int i = 0; i < m.size() && same; ++i) {
          same = std::abs(s[i] - m[i]) <= 1e-9 * std::max(1e-12, params[i].max - params[i].min);
        }
        if (same) return;
      }
      seen.push_back(m);
    };
    add(motions.front().m_a);
    for (std::size_t i = 0; i < motions.size(); ++i) {
      if (i + 1 == motions.size() || !motions[i + 1].continues) add(motions[i].m_b);
    }
    q.distinct_deformations = static_cast<int>(seen.size());
  }

  planner::EquilibriumSolver solver(model, solver_opt);
  planner::EquilibriumResult r = x_start.size() == model.num_coordinates()
                                     ? solver.Solve(motions.front().m_a, x_start)
                                     : solver.SolveCold(motions.front().m_a);
  if (!Fine(r)) {
    q.reason = "the start is not a stable, admissible equilibrium";
    return q;
  }

  // Checks one state; returns why it fails, empty when it passes.
  auto check = [&](const planner::EquilibriumResult& e, const planner::Shape& shape,
                   const planner::Pose& X_WO) -> std::string {
    ++q.states;
    q.max_strain_ratio = std::max(q.max_strain_ratio, StrainRatio(e.strains));
    for (const auto& p : shape.vertices) {
      if (!workspace.contains(X_WO * p)) return "a mesh vertex leaves the workspace";
    }
    for (const auto& p : shape.samples) {
      if (!workspace.contains(X_WO * p)) return "a surface sample leaves the workspace";
    }
    const std::uint64_t key = next_key.fetch_add(1, std::memory_order_relaxed);
    planner::ObstacleProximity prox;
    // InCollision answers with the dilation that holds the clearance between the planner's own
    // check points; a state between them is held to the clearance itself, measured.
    if (checker.MeasureProximity(key, shape, X_WO,
                                 std::max(options.clearance_search, 2.0 * checker.clearance()),
                                 &prox)) {
      q.min_clearance = std::min(q.min_clearance, prox.distance);
      if (prox.distance <= 0.0) return "in collision";
      if (prox.distance < checker.clearance() - 1e-9) {
        return "closer to an obstacle than the clearance (" + std::to_string(prox.distance * 1e3) +
               " mm < " + std::to_string(checker.clearance() * 1e3) + " mm)";
      }
      return {};
    }
    if (checker.InCollision(key, shape, X_WO)) return "in collision (clearance included)";
    return {};
  };
  auto place = [](const planner::Shape& s, const planner::Pose& X) {
    std::vector<Eigen::Vector3d> p(s.samples.size());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = X * s.samples[i];
    return p;
  };

  planner::Shape shape = model.ComputeShape(r.x);
  std::vector<Eigen::Vector3d> p_prev = place(shape, motions.front().X_a);
  if (std::string why = check(r, shape, motions.front().X_a); !why.empty()) {
    q.reason = "at the start: " + why;
    return q;
  }
  const double step = options.check_step;
  planner::Shape segment_shape = shape;  // where the current segment began.
  planner::Pose segment_X = motions.front().X_a;
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const PathMotion& mo = motions[i];
    if (!mo.continues) {
      segment_shape = shape;
      segment_X = mo.X_a;
    }
    const bool deforms = (mo.m_b - mo.m_a).cwiseAbs().maxCoeff() > 0.0;
    const double rigid = planner::RigidMotionBound(mo.X_a, mo.X_b, planner::ShapeRadius(shape));
    const double max_dt = 1.0 / std::max(1.0, std::ceil(rigid / step));
    double dt = max_dt, t = 0.0;
    while (t < 1.0) {
      const double t1 = std::min(1.0, t + dt);
      const planner::Pose X = PoseAt(mo, t1);
      planner::EquilibriumResult next = r;
      if (deforms) {
        const bool guide = mo.guided && mo.x_b.size() == model.num_coordinates();
        next = SolveNear(solver, model, (1.0 - t1) * mo.m_a + t1 * mo.m_b, r.x,
                         guide ? &mo.x_b : nullptr, X, p_prev);
        if (!Fine(next)) {
          q.reason = "motion " + std::to_string(i + 1) + " at " + std::to_string(t1) +
                     ": not a stable, admissible equilibrium";
          return q;
        }
      }
      const planner::Shape s = deforms ? model.ComputeShape(next.x) : shape;
      std::vector<Eigen::Vector3d> p = place(s, X);
      double moved = 0.0;
      for (std::size_t k = 0; k < p.size(); ++k) moved = std::max(moved, (p[k] - p_prev[k]).norm());
      if (moved > step) {
        if (dt <= 1e-4) {
          q.reason = "motion " + std::to_string(i + 1) + " at " + std::to_string(t1) +
                     ": the shape jumps (another equilibrium branch)";
          return q;
        }
        dt *= 0.5;
        continue;
      }
      if (std::string why = check(next, s, X); !why.empty()) {
        q.reason = "motion " + std::to_string(i + 1) + " at " + std::to_string(t1) + ": " + why;
        return q;
      }
      r = std::move(next);
      shape = s;
      p_prev.swap(p);
      t = t1;
      if (moved < 0.5 * step) dt = std::min(max_dt, 2.0 * dt);
    }
    if (mo.x_b.size() == model.num_coordinates()) {
      const double gap = ShapeDistance(shape, model.ComputeShape(mo.x_b));
      if (gap > step) {
        q.reason = "motion " + std::to_string(i + 1) + " ends " + std::to_string(gap * 1e3) +
                   " mm from the planner's shape (another equilibrium branch)";
        return q;
      }
    }
    if (i + 1 == motions.size() || !motions[i + 1].continues) {
      q.length += ShapeDistance(segment_shape, shape) +
                  planner::PlacementDistance(segment_X, mo.X_b, options.radius);
    }
  }
  q.passed = true;
  return q;
}

std::vector<PathMotion> MotionsOf(const planner::PlannedPath& path) {
  std::vector<PathMotion> out;
  auto add = [&](const planner::PathState& a, const planner::PathState& b) {
    PathMotion mo;
    mo.m_a = a.m;
    mo.m_b = b.m;
    mo.X_a = a.X_WO;
    mo.X_b = b.X_WO;
    mo.x_b = b.x;
    mo.guided = true;
    out.push_back(std::move(mo));
  };
  for (const auto& seg : path.segments) {
    if (seg.states.size() < 2) continue;
    if (seg.kind == planner::PathSegment::Kind::kRigid) {
      add(seg.states.front(), seg.states.back());
    } else {
      for (std::size_t i = 0; i + 1 < seg.states.size(); ++i) {
        add(seg.states[i], seg.states[i + 1]);
        out.back().continues = i > 0;
      }
    }
  }
  return out;
}

}  // namespace deformd::bench
