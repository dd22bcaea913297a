#include "deformd/service/plan_validation.h"

#include <time.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>

#include "deformd/planner/roadmap/placement.h"

namespace deformd::service {
namespace {

using planner::PathSegment;
using planner::PathState;

// Fraction of `m` along the straight line of `seg`'s constraints (0 at its front, 1 at its back).
double FractionAlong(const PathSegment& seg, const Eigen::VectorXd& m) {
  const Eigen::VectorXd dm = seg.states.back().m - seg.states.front().m;
  const double len2 = dm.squaredNorm();
  return len2 > 0.0 ? (m - seg.states.front().m).dot(dm) / len2 : 0.0;
}

// The planner's state at fraction s of a deformation segment: blended between the two states that
// bracket s, as the planner's own sampling blends them (planner::TimeParameterize).
Eigen::VectorXd BlendedState(const PathSegment& seg, double s) {
  const bool moves = (seg.states.back().m - seg.states.front().m).squaredNorm() > 0.0;
  std::size_t i = 0;
  double si = 0.0, sj = 1.0;
  for (std::size_t k = 0; k + 1 < seg.states.size(); ++k) {
    i = k;
    si = moves ? FractionAlong(seg, seg.states[k].m) : 0.0;
    sj = moves ? FractionAlong(seg, seg.states[k + 1].m) : 1.0;
    if (s <= sj) break;
  }
  const double w = sj > si ? std::clamp((s - si) / (sj - si), 0.0, 1.0) : 0.0;
  return (1.0 - w) * seg.states[i].x + w * seg.states[i + 1].x;
}

std::string Fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, v);
  return buffer;
}

// Which check a validator reason names (planner::ValidatePath's wording), in the words the
// validator's own check names use.

}  // namespace

int BranchOf(const planner::DeformationLibrary& library, const Eigen::VectorXd& x) {
  if (library.model().num_branches() <= 1) return 0;
  double best = std::numeric_limits<double>::infinity();
  int branch = 0;
  for (const planner::Deformation& d : library.deformations()) {
    if (d.x.size() != x.size()) continue;
    const double d2 = (d.x - x).squaredNorm();
    if (d2 < best) {
      best = d2;
      branch = d.branch;
    }
  }
  return branch;
}

StreamedTrajectory PrepareStreamedTrajectory(const planner::PlannedPath& path,
                                             const planner::DeformationLibrary& library,
                                             const planner::MotionLimits& limits, double rate_hz) {
  StreamedTrajectory out;
  out.samples = planner::TimeParameterize(path, library.model(), limits, rate_hz, false);
  out.path = path;
  if (path.empty() || out.samples.empty()) return out;

  // Each sample's segment, found as TimeParameterize finds it: by the segments' durations.
  std::vector<double> ends;
  double total = 0.0;
  for (const PathSegment& seg : path.segments) {
    planner::PlannedPath one;
    one.segments.push_back(seg);
    total += planner::PathDuration(one, limits);
    ends.push_back(total);
  }
  out.sample_segment.resize(out.samples.size());
  out.segment_samples.assign(path.segments.size(), {0, 0});
  std::size_t g = 0;
  std::size_t last_sample = 0;  // the latest sample of the segments before g.
  std::vector<bool> seen(path.segments.size(), false);
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    while (g + 1 < ends.size() && out.samples[i].t > ends[g]) {
      if (!seen[g]) out.segment_samples[g] = {last_sample, std::min(i, out.samples.size() - 1)};
      ++g;
    }
    out.sample_segment[i] = g;
    if (!seen[g]) out.segment_samples[g].first = i > 0 ? i - 1 : 0;
    seen[g] = true;
    out.segment_samples[g].second = i;
    last_sample = i;
  }
  for (std::size_t k = g + 1; k < path.segments.size(); ++k) {
    out.segment_samples[k] = {last_sample, last_sample};
  }

  // Branches: a rigid segment's state is its front's; a deformation sample's is blended between
  // the planner's states that bracket it, as the planner's own sampling blends them.
  std::vector<int> rigid_branch(path.segments.size(), -1);
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    const PathSegment& seg = path.segments[out.sample_segment[i]];
    planner::TrajectorySample& sample = out.samples[i];
    if (seg.kind == PathSegment::Kind::kRigid) {
      int& b = rigid_branch[out.sample_segment[i]];
      if (b < 0) b = BranchOf(library, seg.states.front().x);
      sample.branch = b;
    } else {
      const double s = std::clamp(FractionAlong(seg, sample.m), 0.0, 1.0);
      sample.branch = BranchOf(library, BlendedState(seg, s));
    }
  }
  return out;
}

namespace {

std::string OffPath(const StreamedTrajectory& streamed, const planner::ElasticModel& model) {
  // Every sample streamed must be a configuration of the validated path: a rigid segment's
  // sample at its m on the placement interpolation the validator walks (InterpolatePlacement),
  // a deformation segment's at its X_WO on its line of m; and the grasp frames it carries must
  // be X_WO's and m's.
  constexpr double kTolerance = 1e-9;
  for (std::size_t i = 0; i < streamed.samples.size(); ++i) {
    const planner::TrajectorySample& sample = streamed.samples[i];
    const std::size_t g = streamed.sample_segment[i];
    const PathSegment& seg = streamed.path.segments[g];
    const PathState& a = seg.states.front();
    const PathState& b = seg.states.back();
    std::string why;
    if (seg.kind == PathSegment::Kind::kRigid) {
      const Eigen::Vector3d dp = b.X_WO.translation() - a.X_WO.translation();
      const Eigen::AngleAxisd turn(a.X_WO.rotation().transpose() * b.X_WO.rotation());
      double s = 0.0;
      if (dp.squaredNorm() > 1e-18) {
        s = (sample.X_WO.translation() - a.X_WO.translation()).dot(dp) / dp.squaredNorm();
      } else if (std::abs(turn.angle()) > 1e-12) {
        const Eigen::AngleAxisd part(a.X_WO.rotation().transpose() * sample.X_WO.rotation());
        s = part.angle() * part.axis().dot(turn.axis()) / turn.angle();
      }
      const planner::Pose on = planner::InterpolatePlacement(a.X_WO, b.X_WO, s);
      if ((sample.m - a.m).cwiseAbs().maxCoeff() > kTolerance) {
        why = "its constraint is not its rigid segment's";
      } else if ((on.matrix() - sample.X_WO.matrix()).cwiseAbs().maxCoeff() > 1e-7) {
        why = "its placement is off its rigid segment's motion";
      }
    } else {
      const double s = FractionAlong(seg, sample.m);
      const Eigen::VectorXd on = (1.0 - s) * a.m + s * b.m;
      if ((sample.X_WO.matrix() - a.X_WO.matrix()).cwiseAbs().maxCoeff() > kTolerance) {
        why = "its placement is not its deformation segment's";
      } else if (s < -1e-9 || s > 1.0 + 1e-9 || (on - sample.m).cwiseAbs().maxCoeff() > 1e-9) {
        why = "its constraint is off its deformation segment's line";
      }
    }
    if (why.empty()) {
      const planner::GraspFrames grasp = model.ComputeGraspFrames(sample.m);
      const planner::Pose X_WA1 = sample.X_WO * grasp.X_OA1;
      const planner::Pose X_WA2 = sample.X_WO * grasp.X_OA2;
      if ((X_WA1.matrix() - sample.X_WA1.matrix()).cwiseAbs().maxCoeff() > 1e-9 ||
          (X_WA2.matrix() - sample.X_WA2.matrix()).cwiseAbs().maxCoeff() > 1e-9) {
        why = "its grasp frames are not X_WO's and m's";
      }
    }
    if (!why.empty()) {
      return "segment " + std::to_string(g) + ": sample " + std::to_string(i) +
             " is not on the validated path: " + why;
    }
  }
  return {};
}

// Which samples of segment `g` a failure of it lies between: the segment cut at each of its
// samples and validated again, as a path of its own (only when it failed: the cuts cost solves).
// A deformation segment's cut states are blended as the planner's sampling blends them. Nothing
// when the cut path passes or fails elsewhere than between two of the segment's samples.
std::optional<std::pair<std::size_t, std::size_t>> LocateFailure(
    const StreamedTrajectory& streamed, std::size_t g, const planner::ElasticModel& model,
    const planner::CollisionChecker& checker, const planner::Box3& workspace) {
  const PathSegment& seg = streamed.path.segments[g];
  const bool rigid = seg.kind == PathSegment::Kind::kRigid;
  struct At {
    PathState state;
    double s;
    std::size_t sample;
  };
  std::vector<At> cuts;
  const auto [before, after] = streamed.segment_samples[g];
  cuts.push_back({seg.states.front(), 0.0, before});
  for (std::size_t i = 0; i < streamed.samples.size(); ++i) {
    if (streamed.sample_segment[i] != g) continue;
    const planner::TrajectorySample& sample = streamed.samples[i];
    At at{seg.states.front(), 0.0, i};
    if (rigid) {
      at.state.X_WO = sample.X_WO;
      if ((at.state.X_WO.matrix() - cuts.back().state.X_WO.matrix()).isZero(1e-12)) continue;
    } else {
      at.s = std::clamp(FractionAlong(seg, sample.m), 0.0, 1.0);
      if (at.s <= cuts.back().s + 1e-12 || at.s >= 1.0 - 1e-12) continue;
      at.state.m = sample.m;
      at.state.x = BlendedState(seg, at.s);
    }
    cuts.push_back(std::move(at));
  }
  cuts.push_back({seg.states.back(), 1.0, after});
  planner::PlannedPath cut;
  for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
    PathSegment sub;
    sub.kind = seg.kind;
    sub.states.push_back(cuts[c].state);
    if (!rigid) {
      for (std::size_t j = 1; j + 1 < seg.states.size(); ++j) {
        const double sj = FractionAlong(seg, seg.states[j].m);
        if (sj > cuts[c].s + 1e-12 && sj < cuts[c + 1].s - 1e-12)
          sub.states.push_back(seg.states[j]);
      }
    }
    sub.states.push_back(cuts[c + 1].state);
    cut.segments.push_back(std::move(sub));
  }
  const planner::ValidationReport report = planner::ValidatePath(cut, model, checker, workspace);
  unsigned long k = 0;
  if (report.valid || std::sscanf(report.reason.c_str(), "segment %lu", &k) != 1 ||
      k + 1 >= cuts.size()) {
    return std::nullopt;
  }
  return std::make_pair(cuts[k].sample, std::max(cuts[k].sample, cuts[k + 1].sample));
}

std::size_t SegmentOf(const std::string& reason) {
  unsigned long parsed = 0;
  return std::sscanf(reason.c_str(), "segment %lu", &parsed) == 1 ? static_cast<std::size_t>(parsed)
                                                                  : 0;
}

}  // namespace

TrajectoryValidation FromValidationReport(
    const planner::ValidationReport& report, const StreamedTrajectory& streamed,
    const std::optional<std::pair<std::size_t, std::size_t>>& located) {
  TrajectoryValidation v;
  v.validated = report.valid;
  v.reason = report.reason;
  v.equilibria_solved = report.equilibria_solved;
  v.collision_checks = report.collision_checks;
  if (report.valid) {
    v.min_clearance_m = report.min_clearance_m;
    return v;
  }
  // kNone on a failed report: a sample off the path (OffPath), before the validator ran.
  v.failed_check =
      report.failed == planner::ValidationCheck::kNone ? "trajectory" : ToString(report.failed);
  const std::size_t segment = report.segment;
  if (segment < streamed.segment_samples.size() && !streamed.samples.empty()) {
    const auto [first, last] = located ? *located : streamed.segment_samples[segment];
    const planner::TrajectorySample& a = streamed.samples[first];
    const planner::TrajectorySample& b = streamed.samples[last];
    const Eigen::Vector3d p = a.X_WO.translation();
    std::ostringstream where;
    where << "between t = " << Fixed(a.t, 3) << " s and " << Fixed(b.t, 3) << " s (samples "
          << first << "-" << last << " of " << streamed.samples.size() << "), object at ("
          << Fixed(p.x(), 3) << ", " << Fixed(p.y(), 3) << ", " << Fixed(p.z(), 3) << ") m";
    v.where = where.str();
  } else {
    v.where = "on the path";
  }
  return v;
}

TrajectoryValidation ValidateStreamedTrajectory(const StreamedTrajectory& streamed,
                                                const planner::ElasticModel& model,
                                                const planner::CollisionChecker& checker,
                                                const planner::Box3& workspace) {
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuSeconds();
  planner::ValidationReport report;
  report.reason = OffPath(streamed, model);
  if (report.reason.empty()) {
    report = planner::ValidatePath(streamed.path, model, checker, workspace);
  } else {
    report.segment = SegmentOf(report.reason);
  }
  std::optional<std::pair<std::size_t, std::size_t>> located;
  if (!report.valid && report.failed != planner::ValidationCheck::kNone &&
      report.failed != planner::ValidationCheck::kMalformed &&
      report.segment < streamed.path.segments.size()) {
    located = LocateFailure(streamed, report.segment, model, checker, workspace);
  }
  TrajectoryValidation v = FromValidationReport(report, streamed, located);
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  v.cpu_seconds = ThreadCpuSeconds() - cpu0;
  return v;
}

namespace {

// Bit for bit: -0 and 0 differ, a NaN equals the same NaN.
bool SameBits(const double* a, const double* b, Eigen::Index n) {
  return n == 0 || std::memcmp(a, b, static_cast<std::size_t>(n) * sizeof(double)) == 0;
}
bool SameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && SameBits(a.data(), b.data(), a.size());
}
bool SameBits(const planner::Pose& a, const planner::Pose& b) {
  return SameBits(a.matrix().data(), b.matrix().data(), 16);
}

bool SameTrajectory(const StreamedTrajectory& a, const StreamedTrajectory& b) {
  if (a.samples.size() != b.samples.size() || a.path.segments.size() != b.path.segments.size() ||
      a.sample_segment != b.sample_segment || a.segment_samples != b.segment_samples) {
    return false;
  }
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const planner::TrajectorySample& p = a.samples[i];
    const planner::TrajectorySample& q = b.samples[i];
    if (!SameBits(&p.t, &q.t, 1) || p.branch != q.branch || !SameBits(p.m, q.m) ||
        !SameBits(p.X_WO, q.X_WO) || !SameBits(p.X_WA1, q.X_WA1) || !SameBits(p.X_WA2, q.X_WA2) ||
        p.p_WS.size() != q.p_WS.size()) {
      return false;
    }
    for (std::size_t k = 0; k < p.p_WS.size(); ++k) {
      if (!SameBits(p.p_WS[k].data(), q.p_WS[k].data(), 3)) return false;
    }
  }
  for (std::size_t g = 0; g < a.path.segments.size(); ++g) {
    const PathSegment& p = a.path.segments[g];
    const PathSegment& q = b.path.segments[g];
    if (p.kind != q.kind || p.states.size() != q.states.size()) return false;
    for (std::size_t k = 0; k < p.states.size(); ++k) {
      if (!SameBits(p.states[k].m, q.states[k].m) || !SameBits(p.states[k].x, q.states[k].x) ||
          !SameBits(p.states[k].X_WO, q.states[k].X_WO)) {
        return false;
      }
    }
  }
  return true;
}

std::size_t TrajectoryBytes(const StreamedTrajectory& t) {
  std::size_t bytes = sizeof(t);
  for (const planner::TrajectorySample& s : t.samples) {
    bytes += sizeof(s) + sizeof(double) * static_cast<std::size_t>(s.m.size()) +
             sizeof(Eigen::Vector3d) * s.p_WS.size();
  }
  for (const PathSegment& seg : t.path.segments) {
    for (const PathState& st : seg.states) {
      bytes += sizeof(st) + sizeof(double) * static_cast<std::size_t>(st.m.size() + st.x.size());
    }
  }
  return bytes + sizeof(std::size_t) * t.sample_segment.size() +
         sizeof(std::pair<std::size_t, std::size_t>) * t.segment_samples.size();
}

}  // namespace

ValidationCache::ValidationCache(std::size_t max_entries, std::size_t max_bytes)
    : max_entries_(max_entries), max_bytes_(max_bytes) {}

std::optional<TrajectoryValidation> ValidationCache::Find(const StreamedTrajectory& streamed,
                                                          const std::shared_ptr<const void>& world,
                                                          const planner::Box3& workspace) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    const std::shared_ptr<const void> held = it->world.lock();
    if (!held || held != world ||
        !SameBits(it->workspace.min().data(), workspace.min().data(), 3) ||
        !SameBits(it->workspace.max().data(), workspace.max().data(), 3) ||
        !SameTrajectory(it->trajectory, streamed)) {
      continue;
    }
    entries_.splice(entries_.begin(), entries_, it);
    return entries_.front().verdict;
  }
  return std::nullopt;
}

void ValidationCache::Store(const StreamedTrajectory& streamed,
                            const std::shared_ptr<const void>& world,
                            const planner::Box3& workspace, const TrajectoryValidation& verdict) {
  if (!verdict.validated || !world || max_entries_ == 0) return;
  const std::size_t bytes = TrajectoryBytes(streamed);
  if (bytes > max_bytes_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  // Entries whose snapshot is gone can never match again.
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (it->world.expired()) {
      bytes_ -= it->bytes;
      it = entries_.erase(it);
    } else {
      ++it;
    }
  }
  while (!entries_.empty() && (entries_.size() >= max_entries_ || bytes_ + bytes > max_bytes_)) {
    bytes_ -= entries_.back().bytes;
    entries_.pop_back();
  }
  entries_.push_front(Entry{world, workspace, streamed, verdict, bytes});
  bytes_ += bytes;
}

std::size_t ValidationCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

std::size_t ValidationCache::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bytes_;
}

TrajectoryValidation ValidateStreamedTrajectory(const StreamedTrajectory& streamed,
                                                const planner::ElasticModel& model,
                                                const planner::CollisionChecker& checker,
                                                const planner::Box3& workspace,
                                                const std::shared_ptr<const void>& world,
                                                ValidationCache* cache) {
  if (cache == nullptr) return ValidateStreamedTrajectory(streamed, model, checker, workspace);
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuSeconds();
  if (std::optional<TrajectoryValidation> kept = cache->Find(streamed, world, workspace)) {
    kept->reused = true;
    kept->equilibria_solved = 0;
    kept->collision_checks = 0;
    kept->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    kept->cpu_seconds = ThreadCpuSeconds() - cpu0;
    return *kept;
  }
  TrajectoryValidation v = ValidateStreamedTrajectory(streamed, model, checker, workspace);
  cache->Store(streamed, world, workspace, v);
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  v.cpu_seconds = ThreadCpuSeconds() - cpu0;
  return v;
}

std::string BoxText(const planner::Box3& box) {
  std::ostringstream out;
  out << std::setprecision(6);
  for (int i = 0; i < 3; ++i) {
    out << (i > 0 ? " x [" : "[") << box.min()[i] << ", " << box.max()[i] << "]";
  }
  out << " m";
  return out.str();
}

double ThreadCpuSeconds() {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0.0;
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void ApplyValidation(const TrajectoryValidation& validation, PlanOutcome* outcome) {
  outcome->validated = validation.validated;
  outcome->min_clearance_m = validation.validated ? validation.min_clearance_m : 0.0;
  outcome->validation_time_s = validation.seconds;
  if (validation.validated) return;
  outcome->status = deformd::srv::VALIDATION_FAILED;
  outcome->trajectory_id = 0;
  outcome->message = "the path found failed validation (" + validation.failed_check + ") " +
                     validation.where + ": " + validation.reason + "; nothing was streamed";
}

}  // namespace deformd::service
