#include "deformd/planner/validation/path_validator.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner {
namespace {

// Shape keys of the validator's own, never reused (its shapes are new at every step).
std::uint64_t FreshKey() {
  static std::atomic<std::uint64_t> next{0};
  return (std::uint64_t{0xFFFF} << 48) | next.fetch_add(1);
}

// a and b: shapes of one model, so their points pair up.
double LargestMove(const Shape& a, const Shape& b) {
  DEFORMD_ASSERT(a.samples.size() == b.samples.size() && a.vertices.size() == b.vertices.size());
  double d2 = 0.0;
  for (std::size_t i = 0; i < a.samples.size() && i < b.samples.size(); ++i) {
    d2 = std::max(d2, (a.samples[i] - b.samples[i]).squaredNorm());
  }
  for (std::size_t i = 0; i < a.vertices.size() && i < b.vertices.size(); ++i) {
    d2 = std::max(d2, (a.vertices[i] - b.vertices[i]).squaredNorm());
  }
  return std::sqrt(d2);
}

double Reach(const Shape& s) {
  double r2 = 0.0;
  for (const auto& p : s.samples) r2 = std::max(r2, p.squaredNorm());
  for (const auto& p : s.vertices) r2 = std::max(r2, p.squaredNorm());
  return std::sqrt(r2);
}

// A deformation segment's straight line in m, from its first state's m0 (s = 0) to its last's m1
// (s = 1), with the planner's states placed on it by their fraction s.
class SegmentLine {
 public:
  explicit SegmentLine(const PathSegment& seg)
      : seg_(seg), m0_(seg.states.front().m), m1_(seg.states.back().m) {
    const Eigen::VectorXd dm = m1_ - m0_;
    const double dm2 = std::max(dm.squaredNorm(), 1e-300);
    for (const PathState& st : seg.states) at_.push_back((st.m - m0_).dot(dm) / dm2);
  }

  Eigen::VectorXd M(double s) const { return (1.0 - s) * m0_ + s * m1_; }

  // The warm start at s: the blend of the planner's two states that bracket s (the re-solved
  // shapes must still be converged, stable, admissible and continuous on their own: the blend only
  // picks the branch).
  Eigen::VectorXd GuessAt(double s) const {
    std::size_t k = 0;
    while (k + 2 < at_.size() && at_[k + 1] < s) ++k;
    const double w =
        at_[k + 1] > at_[k] ? std::clamp((s - at_[k]) / (at_[k + 1] - at_[k]), 0.0, 1.0) : 1.0;
    return Eigen::VectorXd((1.0 - w) * seg_.states[k].x + w * seg_.states[k + 1].x);
  }

  // The next planner state's s after `from`, or 1. Steps land on the planner's states where the
  // surface moves at most max_move between them: there the warm start is the planner's state
  // itself, which the solver verifies (its gradient within tolerance, its Hessian factorised for
  // stability) in place of a search. Where they lie farther apart the step is halved and the
  // states between are solved anew.
  double NextState(double from) const {
    double next = 1.0;
    for (double a : at_) {
      if (a > from + 1e-12 && a < next) next = a;
    }
    return next;
  }

 private:
  const PathSegment& seg_;
  Eigen::VectorXd m0_, m1_;
  std::vector<double> at_;
};

class Walker {
 public:
  Walker(const ElasticModel& model, const CollisionChecker& checker, const Box3& workspace,
         const ValidationOptions& options, ValidationReport* report)
      : model_(model),
        checker_(checker),
        workspace_(workspace),
        solver_(model),
        report_(report),
        max_move_(options.max_move > 0.0 ? options.max_move : 0.5 * checker.resolution()),
        tolerance_(options.shape_tolerance > 0.0 ? options.shape_tolerance : max_move_),
        max_halvings_(options.max_halvings),
        clearance_(options.clearance >= 0.0 ? options.clearance : checker.clearance()),
        reach_(clearance_ + max_move_ + 0.5 * checker.resolution()) {
    report_->clearance_m = clearance_;
    report_->min_clearance_m = std::numeric_limits<double>::infinity();
  }

  // Records the failure of `check` at `fraction` of segment `segment`, the object at X_WO.
  bool Fail(std::size_t segment, ValidationCheck check, const std::string& why,
            double fraction = 0.0, const Pose& X_WO = Pose::Identity()) {
    std::ostringstream out;
    out << "segment " << segment << ": " << why;
    report_->valid = false;
    report_->failed = check;
    report_->reason = out.str();
    report_->segment = segment;
    report_->segment_fraction = fraction;
    report_->X_WO = X_WO;
    return false;
  }

  // Is the equilibrium x at m acceptable (Definitions 3 and 4)? Fills *why and *check when not.
  bool Acceptable(const EquilibriumResult& r, std::string* why, ValidationCheck* check) {
    ++report_->equilibria_solved;
    if (!r.converged()) {
      *why = "the equilibrium does not converge";
      *check = ValidationCheck::kEquilibrium;
    } else if (!r.stable) {
      *why = "the equilibrium is unstable";
      *check = ValidationCheck::kStability;
    } else if (!r.admissible()) {
      std::ostringstream out;
      out << "the equilibrium is beyond the elastic limit (largest |e| " << r.strains.max_stretch
          << " against " << r.strains.stretch_limit << ", largest curvature "
          << r.strains.max_curvature << " 1/m against " << r.strains.curvature_limit << ")";
      *why = out.str();
      *check = ValidationCheck::kElasticLimit;
    } else {
      return true;
    }
    return false;
  }

  // Workspace and clearance of the shape at X_WO, `move` (m) the largest surface move since the
  // previous checked state (0 for the first): fills *why and *check when it fails.
  bool Placed(const Shape& shape, const Pose& X_WO, double move, std::string* why,
              ValidationCheck* check) {
    ++report_->collision_checks;
    auto inside = [&](const std::vector<Eigen::Vector3d>& points) {
      for (const auto& p : points) {
        const Eigen::Vector3d p_W = X_WO * p;
        if (!workspace_.contains(p_W)) {
          std::ostringstream out;
          out << "the object leaves the workspace [" << workspace_.min().transpose() << "] - ["
              << workspace_.max().transpose() << "] m at (" << p_W.transpose() << ") m";
          *why = out.str();
          *check = ValidationCheck::kWorkspace;
          return false;
        }
      }
      return true;
    };
    // Every point lies in the box of the shape's points, so when the box's eight corners at X_WO
    // lie inside the workspace, a convex box, with a hair to spare, so do the points; otherwise
    // point by point, which names the first point outside.
    Box3 local;
    for (const auto& p : shape.vertices) local.extend(p);
    for (const auto& p : shape.samples) local.extend(p);
    bool corners_inside = !local.isEmpty();
    const double hair = 1e-9 * std::max(1.0, workspace_.sizes().maxCoeff());
    for (int c = 0; c < 8 && corners_inside; ++c) {
      const Eigen::Vector3d corner_W = X_WO * local.corner(static_cast<Box3::CornerType>(c));
      corners_inside = (corner_W.array() >= workspace_.min().array() + hair).all() &&
                       (corner_W.array() <= workspace_.max().array() - hair).all();
    }
    if (!corners_inside && (!inside(shape.vertices) || !inside(shape.samples))) return false;
    ObstacleProximity near;
    if (!checker_.MeasureProximity(FreshKey(), shape, X_WO, reach_, &near)) {
      report_->min_clearance_m = 0.0;  // contact only: nothing measured.
      if (checker_.InCollision(FreshKey(), shape, X_WO)) {
        *why = "the object collides with the world";
        *check = ValidationCheck::kCollision;
        return false;
      }
      return true;
    }
    // Nothing within reach: at least reach away, which keeps every bound below a lower bound.
    const double d = std::min(near.distance, reach_);
    // Between the previous state and this one no point comes nearer than (d_prev + d - move) / 2.
    const double between = std::isfinite(previous_distance_) && std::isfinite(d) && move > 0.0
                               ? 0.5 * (previous_distance_ + d - move)
                               : std::min(previous_distance_, d);
    const double least = std::min(d, between);
    previous_distance_ = d;
    report_->min_clearance_m = std::min(report_->min_clearance_m, least);
    const bool unknown = near.kind == ObstacleProximity::Kind::kUnknown;
    if (d == 0.0 || least < clearance_) {
      report_->p_W_obstacle = near.p_W;
      std::ostringstream out;
      if (unknown) {
        out << "the object comes within " << least << " m of space the map does not know (the "
            << "voxel centred at (" << near.p_W.transpose() << ") m), less than the clearance of "
            << clearance_ << " m";
        *check = ValidationCheck::kUnknownSpace;
      } else if (d == 0.0) {
        out << "the object collides with the world at (" << near.p_W.transpose() << ") m";
        *check = ValidationCheck::kCollision;
      } else {
        out << "the object comes within " << least << " m of the obstacle at ("
            << near.p_W.transpose() << ") m, less than the clearance of " << clearance_ << " m";
        *check = ValidationCheck::kClearance;
      }
      *why = out.str();
      return false;
    }
    return true;
  }

  bool Start(const PathState& s) {
    std::string why;
    ValidationCheck check = ValidationCheck::kNone;
    const EquilibriumResult r = solver_.Solve(s.m, s.x);
    if (!Acceptable(r, &why, &check)) return Fail(0, check, "start: " + why, 0.0, s.X_WO);
    x_ = r.x;
    m_ = s.m;
    shape_ = model_.ComputeShape(x_);
    const double gap = LargestMove(shape_, model_.ComputeShape(s.x));
    report_->largest_shape_error = std::max(report_->largest_shape_error, gap);
    if (gap > tolerance_) {
      return Fail(0, ValidationCheck::kEquilibrium,
                  "start: the path's state is not an equilibrium at its m", 0.0, s.X_WO);
    }
    if (!Placed(shape_, s.X_WO, 0.0, &why, &check)) {
      return Fail(0, check, "start: " + why, 0.0, s.X_WO);
    }
    X_ = s.X_WO;
    return true;
  }

  // Rigid motion: translation linear, rotation about the fixed relative axis, at steps bounded by
  // the motion of the farthest point.
  bool Rigid(std::size_t index, const PathSegment& seg) {
    const PathState& a = seg.states.front();
    const PathState& b = seg.states.back();
    if ((a.m - m_).norm() > 1e-9 || (b.m - a.m).norm() > 1e-9) {
      return Fail(index, ValidationCheck::kContinuity,
                  "a rigid segment changes the constraint values", 0.0, a.X_WO);
    }
    if (!Continues(index, a)) return false;
    const Eigen::Matrix3d R = a.X_WO.rotation().transpose() * b.X_WO.rotation();
    const Eigen::AngleAxisd turn(R);
    const Eigen::Vector3d dp = b.X_WO.translation() - a.X_WO.translation();
    const double bound = dp.norm() + std::abs(turn.angle()) * Reach(shape_);
    const int n = std::max(1, static_cast<int>(std::ceil(bound / max_move_)));
    report_->largest_move = std::max(report_->largest_move, bound / n);
    std::string why;
    ValidationCheck check = ValidationCheck::kNone;
    for (int i = 1; i <= n; ++i) {
      const double s = static_cast<double>(i) / n;
      Pose X = Pose::Identity();
      X.linear() = a.X_WO.rotation() * Eigen::AngleAxisd(s * turn.angle(), turn.axis()).matrix();
      X.translation() = a.X_WO.translation() + s * dp;
      if (!Placed(shape_, X, bound / n, &why, &check)) return Fail(index, check, why, s, X);
    }
    X_ = b.X_WO;
    return true;
  }

  // Deformation at a fixed placement: continuation along the straight line of m, from the
  // linear extrapolation of the last two states, halving the step until no point moves more
  // than max_move.
  bool Deform(std::size_t index, const PathSegment& seg) {
    const PathState& a = seg.states.front();
    const PathState& b = seg.states.back();
    if (!Continues(index, a)) return false;
    if (!(b.X_WO.matrix() - a.X_WO.matrix()).isZero(1e-9)) {
      return Fail(index, ValidationCheck::kContinuity, "a deformation segment moves the object",
                  0.0, a.X_WO);
    }
    const SegmentLine line(seg);
    double s = 0.0;
    double ds = 1.0;  // the step the walk may take; clipped to the next planner state.
    Eigen::VectorXd x_prev = x_;
    std::string why;
    ValidationCheck check = ValidationCheck::kNone;
    while (s < 1.0) {
      ds = std::min(ds, 1.0 - s);
      int halvings = 0;
      double step = std::min(ds, line.NextState(s) - s);
      while (true) {
        const double s_next = std::min(1.0, s + step);
        const EquilibriumResult r = solver_.Solve(line.M(s_next), line.GuessAt(s_next));
        bool ok = Acceptable(r, &why, &check);
        Shape next;
        double move = 0.0;
        if (ok) {
          next = model_.ComputeShape(r.x);
          move = LargestMove(shape_, next);
          ok = move <= max_move_;
          if (!ok) {
            why = "the shape jumps (another equilibrium branch)";
            check = ValidationCheck::kBranch;
          }
        }
        if (ok) {
          report_->largest_move = std::max(report_->largest_move, move);
          if (!Placed(next, a.X_WO, move, &why, &check)) {
            return Fail(index, check, why, s_next, a.X_WO);
          }
          x_prev = r.x;
          s = s_next;
          shape_ = std::move(next);
          if (move < 0.25 * max_move_) ds *= 1.5;
          break;
        }
        if (++halvings > max_halvings_ || step < 1e-9) {
          return Fail(index, check, why, s_next, a.X_WO);
        }
        step *= 0.5;
        ds = step;
      }
    }
    x_ = x_prev;
    m_ = b.m;
    const double gap = LargestMove(shape_, model_.ComputeShape(b.x));
    report_->largest_shape_error = std::max(report_->largest_shape_error, gap);
    if (gap > tolerance_) {
      return Fail(index, ValidationCheck::kBranch,
                  "the re-solved shape at the segment's end is not the planner's", 1.0, b.X_WO);
    }
    return true;
  }

 private:
  bool Continues(std::size_t index, const PathState& a) {
    if ((a.m - m_).norm() > 1e-9 || !(a.X_WO.matrix() - X_.matrix()).isZero(1e-9)) {
      return Fail(index, ValidationCheck::kContinuity,
                  "the segment does not start where the previous one ended", 0.0, a.X_WO);
    }
    const double gap = LargestMove(shape_, model_.ComputeShape(a.x));
    report_->largest_shape_error = std::max(report_->largest_shape_error, gap);
    if (gap > tolerance_) {
      return Fail(index, ValidationCheck::kBranch,
                  "the segment starts on another equilibrium branch", 0.0, a.X_WO);
    }
    return true;
  }

  const ElasticModel& model_;
  const CollisionChecker& checker_;
  Box3 workspace_;
  EquilibriumSolver solver_;
  ValidationReport* report_;
  double max_move_, tolerance_;
  int max_halvings_;
  double clearance_, reach_;
  double previous_distance_ = std::numeric_limits<double>::infinity();
  Eigen::VectorXd x_, m_;
  Shape shape_;
  Pose X_ = Pose::Identity();
};

}  // namespace

const char* ToString(ValidationCheck check) {
  switch (check) {
    case ValidationCheck::kNone:
      return "none";
    case ValidationCheck::kMalformed:
      return "malformed";
    case ValidationCheck::kEquilibrium:
      return "equilibrium";
    case ValidationCheck::kStability:
      return "stability";
    case ValidationCheck::kElasticLimit:
      return "elastic_limit";
    case ValidationCheck::kBranch:
      return "branch";
    case ValidationCheck::kContinuity:
      return "continuity";
    case ValidationCheck::kWorkspace:
      return "workspace";
    case ValidationCheck::kCollision:
      return "collision";
    case ValidationCheck::kClearance:
      return "clearance";
    case ValidationCheck::kUnknownSpace:
      return "unknown_space";
  }
  return "?";
}

ValidationReport ValidatePath(const PlannedPath& path, const ElasticModel& model,
                              const CollisionChecker& checker, const Box3& workspace,
                              const ValidationOptions& options) {
  DEFORMD_REQUIRE(std::isfinite(options.max_move) && options.max_move >= 0.0,
                  "validation max_move must be a distance of at least 0 m (0: half the map's "
                  "resolution), got " +
                      std::to_string(options.max_move));
  DEFORMD_REQUIRE(std::isfinite(options.shape_tolerance) && options.shape_tolerance >= 0.0,
                  "validation shape_tolerance must be a distance of at least 0 m (0: max_move), "
                  "got " +
                      std::to_string(options.shape_tolerance));
  DEFORMD_REQUIRE(options.max_halvings >= 0, "validation max_halvings must be at least 0, got " +
                                                 std::to_string(options.max_halvings));
  DEFORMD_REQUIRE(!std::isnan(options.clearance),
                  "validation clearance must be a number (below 0: the checker's clearance)");
  ValidationReport report;
  if (path.empty()) {
    report.failed = ValidationCheck::kMalformed;
    report.reason = "the path is empty";
    return report;
  }
  for (std::size_t i = 0; i < path.segments.size(); ++i) {
    if (path.segments[i].states.size() < 2) {
      report.failed = ValidationCheck::kMalformed;
      report.segment = i;
      report.reason = "segment " + std::to_string(i) + " has fewer than two states";
      return report;
    }
  }
  Walker walker(model, checker, workspace, options, &report);
  if (!walker.Start(path.front())) return report;
  for (std::size_t i = 0; i < path.segments.size(); ++i) {
    const PathSegment& seg = path.segments[i];
    const bool ok =
        seg.kind == PathSegment::Kind::kRigid ? walker.Rigid(i, seg) : walker.Deform(i, seg);
    if (!ok) return report;
  }
  report.valid = true;
  return report;
}

}  // namespace deformd::planner
