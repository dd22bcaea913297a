// The deformation library built and grown (DESIGN.md §4): equilibria of sampled constraints, their
// nearest neighbours, the walks that join them. Its file format is in library_format.cc.
#include "deformd/planner/library/deformation_library.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "deformd/planner/check.h"
#include "deformd/planner/library/branch_guess.h"
#include "deformd/planner/library/constraint_sequence.h"
#include "deformd/planner/library/deformation_index.h"
#include "parallel_for.h"
#include "summary_counts.h"

namespace deformd::planner {
namespace {

using library_detail::CountRefusal;
using library_detail::ParallelFor;

// Samples are minimised in waves of this many constraint samples; a sample whose cold start fails
// is retried from the nearest deformation kept in an earlier wave, so what a sample yields depends
// on its index (and the library it grows) alone, never on the number of threads.
constexpr std::uint64_t kWaveSamples = 64;
// A retry walks from the nearest kept deformation in steps of this much scaled constraint
// distance (each parameter's range counts 1), at most kRetryMaxSteps of them.
constexpr double kRetryStep = 0.05;
constexpr int kRetryMaxSteps = 16;
// Two results of one constraint sample closer than this fraction of max_step_displacement are one
// equilibrium reached from two branch guesses.
constexpr double kDuplicateFraction = 1e-2;
// A walk whose last state is farther than this fraction of max_step_displacement from the target
// deformation ended on another equilibrium at the target's constraint.
constexpr double kEndGapFraction = 0.1;
// Step-count refinements when a walk fails or moves a sample more than allowed per step, and the
// cap on steps.
constexpr int kRefinements = 3;
constexpr int kMaxSteps = 2000;
// A walk's first step count is this many times d_d / max_step_displacement: shapes do not move
// uniformly along the constraint line (on paper-pipe the largest step of a verified walk is 1.24
// times the mean in the median edge, 1.56 in the upper quartile), and a count that is too small
// costs a restart (at 1.0, two walks in five were restarts and 29 of 360 edges were refused for
// outrunning every refinement; at 1.3, 17, for the same number of solves).
constexpr double kFirstStepsFactor = 1.3;

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

EdgeRefusal RefusalOf(ContinuationResult::Status status) {
  switch (status) {
    case ContinuationResult::Status::kBranchJump:
      return EdgeRefusal::kBranchJump;
    case ContinuationResult::Status::kUnstable:
      return EdgeRefusal::kUnstable;
    case ContinuationResult::Status::kInadmissible:
      return EdgeRefusal::kInadmissible;
    case ContinuationResult::Status::kStepTooLong:  // only ever asked for to refine a walk.
    case ContinuationResult::Status::kNotConverged:
    case ContinuationResult::Status::kOk:
      break;
  }
  return EdgeRefusal::kNotConverged;
}

bool SameSolverOptions(const SolverOptions& a, const SolverOptions& b) {
  return a.method == b.method && a.gradient_tolerance == b.gradient_tolerance &&
         a.max_iterations == b.max_iterations;
}

bool SameFixedOptions(const LibraryBuildOptions& a, const LibraryBuildOptions& b) {
  return a.seed == b.seed && a.max_step_displacement == b.max_step_displacement &&
         SameSolverOptions(a.solver, b.solver) &&
         a.continuation.jump_factor == b.continuation.jump_factor &&
         a.continuation.max_jump == b.continuation.max_jump;
}

// Distance between constraints scaled by each parameter's range (a zero range counts as 1).
double ScaledConstraintDistance(const std::vector<ConstraintParameter>& parameters,
                                const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const double span = parameters[i].max - parameters[i].min;
    const double d = (a[i] - b[i]) / (span > 0.0 ? span : 1.0);
    sum += d * d;
  }
  return sum;
}

}  // namespace

const char* EdgeRefusalName(EdgeRefusal reason) {
  switch (reason) {
    case EdgeRefusal::kBranchJump:
      return "branch jump";
    case EdgeRefusal::kUnstable:
      return "unstable";
    case EdgeRefusal::kInadmissible:
      return "beyond elastic limits";
    case EdgeRefusal::kNotConverged:
      return "not converged";
  }
  return "unknown";
}

DeformationLibrary::DeformationLibrary(std::shared_ptr<const ElasticModel> model)
    : model_(std::move(model)) {
  DEFORMD_REQUIRE(model_, "a deformation library needs a model");
}

std::size_t DeformationLibrary::edge_state_bytes() const {
  std::size_t bytes = 0;
  for (const DeformationEdge& e : edges_) {
    for (const Eigen::VectorXd& x : e.states)
      bytes += sizeof(double) * static_cast<std::size_t>(x.size());
  }
  return bytes;
}

void DeformationLibrary::DropEdgeStates() {
  for (DeformationEdge& e : edges_) std::vector<Eigen::VectorXd>().swap(e.states);
}

void DeformationLibrary::RebuildAdjacency() {
  adjacency_.assign(deformations_.size(), {});
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    adjacency_[edges_[e].a].push_back(static_cast<std::uint32_t>(e));
    adjacency_[edges_[e].b].push_back(static_cast<std::uint32_t>(e));
  }
}

DeformationId DeformationLibrary::NearestByConstraint(const Eigen::VectorXd& m) const {
  DEFORMD_REQUIRE(!deformations_.empty(), "the deformation library is empty");
  DEFORMD_REQUIRE(m.size() == model_->num_constraints(),
                  "a constraint of " + std::to_string(m.size()) + " values for a model with " +
                      std::to_string(model_->num_constraints()));
  const auto& parameters = model_->constraint_parameters();
  DeformationId best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (const Deformation& d : deformations_) {
    const double dist = ScaledConstraintDistance(parameters, m, d.m);
    if (dist < best_d) {
      best_d = dist;
      best = d.id;
    }
  }
  return best;
}

EdgeCheck DeformationLibrary::ConnectDeformations(DeformationId a, DeformationId b,
                                                  EquilibriumSolver& solver) const {
  DEFORMD_REQUIRE(
      a < deformations_.size() && b < deformations_.size(),
      "deformation id out of range (the library has " + std::to_string(deformations_.size()) + ")");
  EdgeCheck check;
  const Deformation& A = deformations_[a];
  const Deformation& B = deformations_[b];
  const double delta = options_.max_step_displacement;
  const double distance = DeformationDistance(A.shape, B.shape);
  double steps = std::max(1.0, std::ceil(kFirstStepsFactor * distance / delta));
  check.reason = EdgeRefusal::kBranchJump;
  for (int attempt = 0; attempt <= kRefinements && steps <= kMaxSteps; ++attempt) {
    ContinuationOptions co = options_.continuation;
    co.steps = static_cast<int>(steps);
    // A walk stops at its first step that moves a sample more than delta: it needs refining, and
    // walking the rest would be wasted (three edges in four were walked twice without this).
    co.max_step_move = delta;
    ContinuationResult walk = FollowConstraintPath(solver, A.m, A.x, B.m, co);
    if (walk.status == ContinuationResult::Status::kStepTooLong) {
      steps = std::ceil(steps * walk.max_step_displacement / delta * 1.25);
      check.reason = EdgeRefusal::kBranchJump;
      continue;
    }
    if (walk.status != ContinuationResult::Status::kOk) {
      // A coarse first step starts from a's own state (no extrapolation yet) and can fall into
      // another minimum; only a walk that also fails when refined is refused. A later step that
      // passed the jump test, extrapolated from steps that each moved at most delta, is on the
      // branch being followed: when that branch loses stability or its limits there, a finer
      // walk finds the same (on the cable, refining those cost a fifth of the build and never
      // made an edge).
      check.reason = RefusalOf(walk.status);
      const bool branch_fails =
          walk.failed_step > 1 && (walk.status == ContinuationResult::Status::kUnstable ||
                                   walk.status == ContinuationResult::Status::kInadmissible);
      if (attempt == kRefinements || branch_fails) return check;
      steps = 2 * steps + 1;
      continue;
    }
    DEFORMD_DEMAND(walk.states.size() == static_cast<std::size_t>(co.steps) + 1,
                   "a walk that succeeded has every state from a to b");
    // The end must be b itself: the same constraint can hold another equilibrium (a plate bent
    // the other way), which a walk from a never reaches without a jump.
    const double end_gap = DeformationDistance(model_->ComputeShape(walk.states.back()), B.shape);
    if (end_gap > kEndGapFraction * delta) {
      check.reason = EdgeRefusal::kBranchJump;
      return check;
    }
    // EdgeStates hands out b's own state as the last one: count the last step to it.
    const std::size_t n = walk.states.size();
    const double last_step =
        DeformationDistance(n > 2 ? model_->ComputeShape(walk.states[n - 2]) : A.shape, B.shape);
    const double moved = std::max(walk.max_step_displacement, last_step);
    if (moved <= delta) {
      check.made = true;
      check.edge = DeformationEdge{a, b, co.steps, moved, distance, {}};
      // The walk's own states between the ends (EdgeStates hands out a's and b's for the ends).
      check.edge.states.assign(std::make_move_iterator(walk.states.begin() + 1),
                               std::make_move_iterator(walk.states.end() - 1));
      return check;
    }
    // The shape moved faster than the straight line predicts: refine so each step stays within
    // delta. A shape that keeps outrunning any step count is jumping.
    steps = std::ceil(steps * moved / delta * 1.25);
    check.reason = EdgeRefusal::kBranchJump;
  }
  return check;
}

bool DeformationLibrary::EdgeStates(std::uint32_t edge_index, DeformationId from,
                                    EquilibriumSolver& solver,
                                    std::vector<Eigen::VectorXd>* states) const {
  DEFORMD_REQUIRE(edge_index < edges_.size(), "edge index " + std::to_string(edge_index) +
                                                  " out of range (the library has " +
                                                  std::to_string(edges_.size()) + " edges)");
  const DeformationEdge& edge = edges_[edge_index];
  DEFORMD_REQUIRE(from == edge.a || from == edge.b, "deformation " + std::to_string(from) +
                                                        " is not an end of edge " +
                                                        std::to_string(edge_index));
  DEFORMD_REQUIRE(
      &solver.model() == model_.get() || solver.model().ParameterText() == model_->ParameterText(),
      "EdgeStates needs a solver for the library's model");
  // The walk is reproduced with the library's own solver options, so bit for bit the same.
  std::optional<EquilibriumSolver> own;
  EquilibriumSolver* walker = &solver;
  if (!SameSolverOptions(solver.options(), options_.solver)) {
    own.emplace(*model_, options_.solver);
    walker = &*own;
  }
  const Deformation& A = deformations_[edge.a];
  const Deformation& B = deformations_[edge.b];
  if (edge.states_stored()) {
    states->clear();
    states->reserve(edge.states.size() + 2);
    states->push_back(A.x);
    states->insert(states->end(), edge.states.begin(), edge.states.end());
    states->push_back(B.x);
    if (from == edge.b) std::reverse(states->begin(), states->end());
    return true;
  }
  ContinuationOptions co = options_.continuation;
  co.steps = edge.steps;
  ContinuationResult walk = FollowConstraintPath(*walker, A.m, A.x, B.m, co);
  if (walk.status != ContinuationResult::Status::kOk ||
      walk.states.size() != static_cast<std::size_t>(edge.steps) + 1) {
    return false;
  }
  walk.states.front() = A.x;
  walk.states.back() = B.x;
  if (from == edge.b) std::reverse(walk.states.begin(), walk.states.end());
  *states = std::move(walk.states);
  return true;
}

// ---- Growth: the three phases of Grow (§4.3 node generation and connection, deformation half).

namespace {

using Progress = std::function<void(const LibraryBuildProgress&)>;

void Report(const Progress& progress, const char* phase, std::size_t done, std::size_t total,
            Clock::time_point since) {
  if (progress) progress(LibraryBuildProgress{phase, done, total, SecondsSince(since)});
}

using Pair = std::pair<DeformationId, DeformationId>;

enum class Outcome { kKept, kUnstable, kInadmissible, kNotConverged };

// One (constraint sample, branch) minimised.
struct Trial {
  Outcome outcome = Outcome::kNotConverged;
  Eigen::VectorXd m;
  EquilibriumResult result;
};

// Minimises `sample` from `branch`'s guess; a cold start that fails or falls on a saddle follows
// the straight constraint line from the nearest deformation of this branch in `kept` (Fig. 4
// continuation), which tracks a stable equilibrium as long as one exists on the way.
Trial SolveSample(const ElasticModel& model, const ConstraintSequence& sequence,
                  std::uint64_t sample, int branch, const std::vector<Deformation>& kept,
                  const ContinuationOptions& continuation, EquilibriumSolver& solver) {
  Trial trial;
  trial.m = sequence.Sample(sample);
  trial.result = solver.Solve(trial.m, BranchGuess(model, trial.m, branch));
  if (!trial.result.converged() || !trial.result.stable) {
    const auto& parameters = model.constraint_parameters();
    const Deformation* nearest = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (const Deformation& d : kept) {
      if (d.branch != branch) continue;
      const double dist = ScaledConstraintDistance(parameters, trial.m, d.m);
      if (dist < best) {
        best = dist;
        nearest = &d;
      }
    }
    if (nearest != nullptr) {
      ContinuationOptions co = continuation;
      co.steps =
          std::clamp(static_cast<int>(std::ceil(std::sqrt(best) / kRetryStep)), 1, kRetryMaxSteps);
      const ContinuationResult walk =
          FollowConstraintPath(solver, nearest->m, nearest->x, trial.m, co);
      if (walk.status == ContinuationResult::Status::kOk) {
        DEFORMD_DEMAND(!walk.states.empty(), "a walk that succeeded ends on a state");
        EquilibriumResult warm = solver.Solve(trial.m, walk.states.back());
        if (warm.converged() && warm.stable) trial.result = std::move(warm);
      }
    }
  }
  const EquilibriumResult& r = trial.result;
  trial.outcome = !r.converged()    ? Outcome::kNotConverged
                  : !r.stable       ? Outcome::kUnstable
                  : !r.admissible() ? Outcome::kInadmissible
                                    : Outcome::kKept;
  return trial;
}

// Appends the kept trials of one wave to `deformations` in (sample, branch) order; a branch guess
// that fell onto a lower branch's equilibrium of the same sample is a duplicate.
void KeepWave(const ElasticModel& model, std::vector<Trial>& trials, std::uint64_t wave_begin,
              int branches, double max_step_displacement, std::vector<Deformation>* deformations,
              LibraryBuildSummary* added) {
  for (std::size_t t = 0; t < trials.size(); ++t) {
    Trial& trial = trials[t];
    switch (trial.outcome) {
      case Outcome::kNotConverged:
        ++added->rejected_not_converged;
        continue;
      case Outcome::kUnstable:
        ++added->rejected_unstable;
        continue;
      case Outcome::kInadmissible:
        ++added->rejected_inadmissible;
        continue;
      case Outcome::kKept:
        break;
    }
    Deformation d;
    d.id = static_cast<DeformationId>(deformations->size());
    d.sample = wave_begin + t / branches;
    d.branch = static_cast<int>(t % branches);
    d.m = std::move(trial.m);
    d.x = std::move(trial.result.x);
    d.energy = trial.result.energy;
    d.strains = trial.result.strains;
    d.shape = model.ComputeShape(d.x);
    d.grasp = model.ComputeGraspFrames(d.m);
    bool duplicate = false;
    for (auto it = deformations->rbegin(); it != deformations->rend() && it->sample == d.sample;
         ++it) {
      if (DeformationDistance(it->shape, d.shape) < kDuplicateFraction * max_step_displacement) {
        duplicate = true;
        break;
      }
    }
    if (duplicate) {
      ++added->rejected_duplicate;
      continue;
    }
    deformations->push_back(std::move(d));
    ++added->kept;
  }
}

// Phase 1: minimises every (sample, branch) of samples [first, last), wave by wave (§4.3 node
// generation, without the placements: those are the roadmap's), and keeps what is admissible
// and stable. `options` are the library's (fixed) options.
void AddDeformations(const ElasticModel& model, const LibraryBuildOptions& options,
                     std::uint64_t first, std::uint64_t last,
                     std::vector<EquilibriumSolver>& solvers, const Progress& progress,
                     std::vector<Deformation>* deformations, LibraryBuildSummary* added) {
  const ConstraintSequence sequence(model.constraint_parameters(), options.seed);
  const int branches = NumBranches(model);
  const std::size_t total_trials = static_cast<std::size_t>(last - first) * branches;
  const auto phase_start = Clock::now();
  std::size_t trials_done = 0;
  for (std::uint64_t wave_begin = first; wave_begin < last;) {
    const std::uint64_t wave_end = std::min(last, (wave_begin / kWaveSamples + 1) * kWaveSamples);
    const std::size_t count = static_cast<std::size_t>(wave_end - wave_begin) * branches;
    std::vector<Trial> trials(count);
    ParallelFor(
        count, static_cast<int>(solvers.size()),
        [&](std::size_t t, int worker) {
          trials[t] = SolveSample(model, sequence, wave_begin + t / branches,
                                  static_cast<int>(t % branches), *deformations,
                                  options.continuation, solvers[worker]);
        },
        [&](std::size_t done) {
          Report(progress, "deformations", trials_done + done, total_trials, phase_start);
        });
    trials_done += count;
    KeepWave(model, trials, wave_begin, branches, options.max_step_displacement, deformations,
             added);
    wave_begin = wave_end;
  }
}

// Phase 2: the K nearest of every deformation by d_d (§4.3 node connection), as ordered pairs
// (lower id first) without repeats; pairs already tried (made or refused) are not tried again.
std::vector<Pair> CandidatePairs(const std::vector<Deformation>& deformations,
                                 const std::vector<DeformationEdge>& edges,
                                 const std::vector<RefusedEdge>& refused, int neighbors, int jobs,
                                 const Progress& progress) {
  std::vector<Pair> candidates;
  if (neighbors <= 0 || deformations.size() <= 1) return candidates;
  std::vector<const Shape*> shapes;
  shapes.reserve(deformations.size());
  for (const Deformation& d : deformations) shapes.push_back(&d.shape);
  const DeformationIndex index(shapes);
  std::vector<std::vector<std::pair<std::uint32_t, double>>> nearest(deformations.size());
  const auto neighbors_start = Clock::now();
  ParallelFor(
      deformations.size(), jobs,
      [&](std::size_t i, int) {
        nearest[i] = index.Nearest(deformations[i].shape, neighbors, static_cast<std::int64_t>(i));
      },
      [&](std::size_t done) {
        Report(progress, "neighbors", done, deformations.size(), neighbors_start);
      });
  std::vector<Pair> tried;
  tried.reserve(edges.size() + refused.size());
  for (const DeformationEdge& e : edges) tried.emplace_back(e.a, e.b);
  for (const RefusedEdge& e : refused) tried.emplace_back(e.a, e.b);
  std::sort(tried.begin(), tried.end());
  for (std::size_t i = 0; i < nearest.size(); ++i) {
    for (const auto& [j, dist] : nearest[i]) {
      const DeformationId a = static_cast<DeformationId>(i);
      const Pair pair{std::min(a, j), std::max(a, j)};
      if (!std::binary_search(tried.begin(), tried.end(), pair)) candidates.push_back(pair);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  return candidates;
}

// Phase 3: walks every candidate pair (§4.3 local planner, deformation half).
std::vector<EdgeCheck> VerifyPairs(const DeformationLibrary& library,
                                   const std::vector<Pair>& candidates,
                                   std::vector<EquilibriumSolver>& solvers,
                                   const Progress& progress) {
  std::vector<EdgeCheck> checks(candidates.size());
  const auto edges_start = Clock::now();
  ParallelFor(
      candidates.size(), static_cast<int>(solvers.size()),
      [&](std::size_t c, int worker) {
        checks[c] =
            library.ConnectDeformations(candidates[c].first, candidates[c].second, solvers[worker]);
      },
      [&](std::size_t done) { Report(progress, "edges", done, candidates.size(), edges_start); });
  return checks;
}

void AddToTotals(const LibraryBuildSummary& added, LibraryBuildSummary* total) {
  total->samples += added.samples;
  total->kept += added.kept;
  total->rejected_unstable += added.rejected_unstable;
  total->rejected_inadmissible += added.rejected_inadmissible;
  total->rejected_not_converged += added.rejected_not_converged;
  total->rejected_duplicate += added.rejected_duplicate;
  total->edges_made += added.edges_made;
  total->edges_refused_jump += added.edges_refused_jump;
  total->edges_refused_unstable += added.edges_refused_unstable;
  total->edges_refused_inadmissible += added.edges_refused_inadmissible;
  total->edges_refused_not_converged += added.edges_refused_not_converged;
  total->seconds += added.seconds;
}

}  // namespace

LibraryBuildSummary DeformationLibrary::Grow(const LibraryBuildOptions& options,
                                             const Progress& progress) {
  DEFORMD_REQUIRE(options.samples >= 0, "samples must be 0 or more");
  DEFORMD_REQUIRE(options.neighbors >= 0, "neighbors must be 0 or more");
  DEFORMD_REQUIRE(options.jobs >= 1, "jobs must be 1 or more");
  DEFORMD_REQUIRE(options.max_step_displacement > 0.0,
                  "max_step_displacement must be more than 0 m");
  const bool fresh = deformations_.empty() && samples_drawn_ == 0;
  DEFORMD_REQUIRE(fresh || SameFixedOptions(options, options_),
                  "growing a library needs the seed, step displacement and solver options it was "
                  "built with (seed " +
                      std::to_string(options_.seed) + ", max step " +
                      std::to_string(options_.max_step_displacement) + " m)");
  const int keep_samples = fresh ? 0 : options_.samples;
  options_ = options;
  options_.samples = keep_samples + options.samples;

  const auto start = Clock::now();
  LibraryBuildSummary added;
  std::vector<EquilibriumSolver> solvers;
  solvers.reserve(options.jobs);
  for (int j = 0; j < options.jobs; ++j) solvers.emplace_back(*model_, options_.solver);

  const std::uint64_t last = samples_drawn_ + static_cast<std::uint64_t>(options.samples);
  AddDeformations(*model_, options_, samples_drawn_, last, solvers, progress, &deformations_,
                  &added);
  samples_drawn_ = last;
  added.samples = options.samples;
  adjacency_.resize(deformations_.size());

  const std::vector<Pair> candidates =
      CandidatePairs(deformations_, edges_, refused_, options.neighbors, options.jobs, progress);
  std::vector<EdgeCheck> checks = VerifyPairs(*this, candidates, solvers, progress);
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (checks[c].made) {
      if (!options.keep_edge_states) checks[c].edge.states = {};
      edges_.push_back(std::move(checks[c].edge));
      ++added.edges_made;
      continue;
    }
    refused_.push_back(RefusedEdge{candidates[c].first, candidates[c].second, checks[c].reason});
    CountRefusal(checks[c].reason, &added);
  }
  RebuildAdjacency();
  added.seconds = SecondsSince(start);
  AddToTotals(added, &summary_);
  return added;
}

DeformationLibrary BuildLibrary(std::shared_ptr<const ElasticModel> model,
                                const LibraryBuildOptions& options,
                                const std::function<void(const LibraryBuildProgress&)>& progress,
                                LibraryBuildSummary* summary) {
  DeformationLibrary library(std::move(model));
  const LibraryBuildSummary s = library.Grow(options, progress);
  if (summary != nullptr) *summary = s;
  return library;
}

}  // namespace deformd::planner
