#include "deformd/planner/library/deformation_library.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "../byte_codec.h"
#include "deformd/planner/library/branch_guess.h"
#include "deformd/planner/library/checksum.h"
#include "deformd/planner/library/constraint_sequence.h"
#include "deformd/planner/library/deformation_index.h"
#include "parallel_for.h"

namespace deformd::planner {
namespace {

using library_detail::ByteReader;
using library_detail::ByteWriter;
using library_detail::OutOfBytes;
using library_detail::ParallelFor;

// File format, version 2, every number little-endian, doubles as their IEEE 754 bits:
//   "DEFORMDL" | u32 version | text model type | text ParameterText() | u64 FNV-1a of that text |
//   u32 constraints | u32 coordinates | u64 body length | u64 body FNV-1a | u64 header FNV-1a
//   (over every byte before it) | body.
// Body: build options (seed, samples drawn, K, max step, solver and continuation settings),
// rejection counts, deformations (sample, branch, m, x, energy, strains, grasp frames, surface
// samples, vertices unless they are the samples, triangles unless the previous deformation's,
// bounds), edges (a, b, steps, largest step move, d_d, then u8 1 and the steps - 1 intermediate
// states of its walk as `coordinates` doubles each, or u8 0) and refused pairs (a, b, reason).
// Version 1 is the same without the edges' states (neither the flag nor the states).
// A text is a u64 length and its bytes; a vector a u64 count and its items.
constexpr char kMagic[8] = {'D', 'E', 'F', 'O', 'R', 'M', 'D', 'L'};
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

std::string Hex(std::uint64_t v) {
  char text[19];
  std::snprintf(text, sizeof text, "0x%016llx", static_cast<unsigned long long>(v));
  return text;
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

// The first line where two parameter texts differ, for a message a user can act on.
std::string FirstDifference(const std::string& ours, const std::string& theirs) {
  std::size_t a = 0, b = 0;
  while (a < ours.size() || b < theirs.size()) {
    const std::size_t ea = std::min(ours.find('\n', a), ours.size());
    const std::size_t eb = std::min(theirs.find('\n', b), theirs.size());
    const std::string la = ours.substr(a, ea - a), lb = theirs.substr(b, eb - b);
    if (la != lb) return "library has '" + la + "', object has '" + lb + "'";
    a = ea + 1;
    b = eb + 1;
  }
  return "the texts are equal";
}

void CountRefusal(EdgeRefusal reason, LibraryBuildSummary* s) {
  switch (reason) {
    case EdgeRefusal::kBranchJump:
      ++s->edges_refused_jump;
      break;
    case EdgeRefusal::kUnstable:
      ++s->edges_refused_unstable;
      break;
    case EdgeRefusal::kInadmissible:
      ++s->edges_refused_inadmissible;
      break;
    case EdgeRefusal::kNotConverged:
      ++s->edges_refused_not_converged;
      break;
  }
}

// ---- The file: header (magic, version, object, lengths, checksums) then body. ----

struct Header {
  std::uint32_t format_version = 0;
  std::string model_type;
  std::string parameter_text;
  std::uint64_t parameter_hash = 0;
  std::uint32_t num_constraints = 0;
  std::uint32_t num_coordinates = 0;
  std::uint64_t body_length = 0;
  std::uint64_t body_checksum = 0;
};

void WriteOptions(const LibraryBuildOptions& o, std::uint64_t samples_drawn, ByteWriter* w) {
  w->U64(o.seed);
  w->U64(samples_drawn);
  w->U32(static_cast<std::uint32_t>(o.neighbors));
  w->F64(o.max_step_displacement);
  w->U8(o.solver.method == SolverOptions::Method::kNewton ? 0 : 1);
  w->F64(o.solver.gradient_tolerance);
  w->U32(static_cast<std::uint32_t>(o.solver.max_iterations));
  w->F64(o.continuation.jump_factor);
  w->F64(o.continuation.max_jump);
}

LibraryBuildOptions ReadOptions(ByteReader* r, std::uint64_t* samples_drawn) {
  LibraryBuildOptions o;
  o.seed = r->U64();
  *samples_drawn = r->U64();
  o.samples = static_cast<int>(std::min<std::uint64_t>(*samples_drawn, 1u << 30));
  o.neighbors = static_cast<int>(r->U32());
  o.max_step_displacement = r->F64();
  o.solver.method =
      r->U8() == 0 ? SolverOptions::Method::kNewton : SolverOptions::Method::kConjugateGradient;
  o.solver.gradient_tolerance = r->F64();
  o.solver.max_iterations = static_cast<int>(r->U32());
  o.continuation.jump_factor = r->F64();
  o.continuation.max_jump = r->F64();
  return o;
}

void WriteCounts(const LibraryBuildSummary& s, ByteWriter* w) {
  w->U64(s.samples);
  w->U64(s.rejected_unstable);
  w->U64(s.rejected_inadmissible);
  w->U64(s.rejected_not_converged);
  w->U64(s.rejected_duplicate);
}

void ReadCounts(ByteReader* r, LibraryBuildSummary* s) {
  s->samples = r->U64();
  s->rejected_unstable = r->U64();
  s->rejected_inadmissible = r->U64();
  s->rejected_not_converged = r->U64();
  s->rejected_duplicate = r->U64();
}

// Reads and checks the header; returns the offset where the body starts.
std::size_t ReadHeader(const std::string& bytes, const std::string& path, Header* h) {
  if (bytes.size() < sizeof kMagic) {
    if (bytes.compare(0, bytes.size(), kMagic, bytes.size()) == 0) {
      throw std::runtime_error("library file '" + path + "' is truncated: it has only " +
                               std::to_string(bytes.size()) + " bytes, not even a header");
    }
    throw std::runtime_error("'" + path +
                             "' is not a deformd deformation library (no DEFORMDL mark)");
  }
  if (bytes.compare(0, sizeof kMagic, kMagic, sizeof kMagic) != 0) {
    throw std::runtime_error("'" + path +
                             "' is not a deformd deformation library (no DEFORMDL mark)");
  }
  ByteReader r(std::string_view(bytes).substr(sizeof kMagic));
  try {
    h->format_version = r.U32();
    if (h->format_version < DeformationLibrary::kOldestFormatVersion ||
        h->format_version > DeformationLibrary::kFormatVersion) {
      throw std::runtime_error("library file '" + path + "' has format version " +
                               std::to_string(h->format_version) +
                               "; this deformd reads versions " +
                               std::to_string(DeformationLibrary::kOldestFormatVersion) + " to " +
                               std::to_string(DeformationLibrary::kFormatVersion) +
                               ": rebuild it with 'deformctl precompute'");
    }
    h->model_type = r.Text();
    h->parameter_text = r.Text();
    h->parameter_hash = r.U64();
    h->num_constraints = r.U32();
    h->num_coordinates = r.U32();
    h->body_length = r.U64();
    h->body_checksum = r.U64();
    const std::size_t checked = sizeof kMagic + r.position();
    const std::uint64_t header_checksum = r.U64();
    if (header_checksum != HashBytes(std::string_view(bytes).substr(0, checked)) ||
        h->parameter_hash != HashBytes(h->parameter_text)) {
      throw std::runtime_error("library file '" + path +
                               "' has a corrupt header (its checksum does not match)");
    }
  } catch (const OutOfBytes&) {
    throw std::runtime_error("library file '" + path +
                             "' is truncated: it ends inside its header (" +
                             std::to_string(bytes.size()) + " bytes)");
  }
  const std::size_t body_start = sizeof kMagic + r.position();
  const std::uint64_t have = bytes.size() - body_start;
  if (have < h->body_length) {
    throw std::runtime_error("library file '" + path + "' is truncated: its body has " +
                             std::to_string(have) + " of " + std::to_string(h->body_length) +
                             " bytes");
  }
  if (have > h->body_length) {
    throw std::runtime_error("library file '" + path +
                             "' is corrupt: " + std::to_string(have - h->body_length) +
                             " unexpected bytes after its body");
  }
  const std::uint64_t checksum = HashBytes(std::string_view(bytes).substr(body_start));
  if (checksum != h->body_checksum) {
    throw std::runtime_error("library file '" + path + "' has a corrupt body: checksum " +
                             Hex(checksum) + " instead of " + Hex(h->body_checksum));
  }
  return body_start;
}

void CheckObject(const Header& h, const ElasticModel& model, const std::string& path) {
  const std::string text = model.ParameterText();
  const std::uint64_t hash = HashBytes(text);
  if (h.model_type != model.type() || h.parameter_hash != hash) {
    std::string why = h.model_type != model.type()
                          ? "the library is for a " + h.model_type + ", the object is a " +
                                std::string(model.type())
                          : "parameter hash " + Hex(h.parameter_hash) + " vs " + Hex(hash) +
                                "; first difference: " + FirstDifference(h.parameter_text, text);
    throw std::runtime_error("library file '" + path +
                             "' was built for another object's parameters: " + why);
  }
  if (static_cast<int>(h.num_constraints) != model.num_constraints() ||
      static_cast<int>(h.num_coordinates) != model.num_coordinates()) {
    throw std::runtime_error("library file '" + path + "' was built for another object: " +
                             std::to_string(h.num_constraints) + " constraints and " +
                             std::to_string(h.num_coordinates) + " coordinates, the object has " +
                             std::to_string(model.num_constraints()) + " and " +
                             std::to_string(model.num_coordinates()));
  }
}

[[noreturn]] void CorruptBody(const std::string& path, const std::string& what) {
  throw std::runtime_error("library file '" + path + "' has a corrupt body: " + what);
}

struct Body {
  LibraryBuildOptions options;
  std::uint64_t samples_drawn = 0;
  LibraryBuildSummary summary;
  std::vector<Deformation> deformations;
  std::vector<DeformationEdge> edges;
  std::vector<RefusedEdge> refused;
};

// Decodes a body whose checksum has been verified; still checks every size and index, so a
// damaged file can never index out of range.
Body DecodeBody(std::string_view bytes, const Header& h, const std::string& path) {
  Body body;
  ByteReader r(bytes);
  try {
    body.options = ReadOptions(&r, &body.samples_drawn);
    ReadCounts(&r, &body.summary);
    const std::uint64_t n = r.Count(1);
    body.deformations.reserve(n);
    for (std::uint64_t i = 0; i < n; ++i) {
      Deformation d;
      d.id = static_cast<DeformationId>(i);
      d.sample = r.U64();
      d.branch = static_cast<int>(r.U32());
      d.m = r.Vector();
      d.x = r.Vector();
      if (d.m.size() != static_cast<Eigen::Index>(h.num_constraints) ||
          d.x.size() != static_cast<Eigen::Index>(h.num_coordinates)) {
        CorruptBody(path, "deformation " + std::to_string(i) + " has the wrong size");
      }
      d.energy = r.F64();
      d.strains.max_stretch = r.F64();
      d.strains.max_curvature = r.F64();
      d.strains.stretch_limit = r.F64();
      d.strains.curvature_limit = r.F64();
      d.grasp.X_OA1 = r.Isometry();
      d.grasp.X_OA2 = r.Isometry();
      d.shape.samples.resize(r.Count(24));
      for (auto& p : d.shape.samples) p = r.Point();
      if (r.U8() == 1) {
        d.shape.vertices = d.shape.samples;
      } else {
        d.shape.vertices.resize(r.Count(24));
        for (auto& p : d.shape.vertices) p = r.Point();
      }
      if (r.U8() == 1) {
        if (i == 0) CorruptBody(path, "the first deformation has no triangles of its own");
        d.shape.triangles = body.deformations.back().shape.triangles;
      } else {
        d.shape.triangles.resize(r.Count(12));
        for (auto& t : d.shape.triangles) {
          for (int k = 0; k < 3; ++k) t[k] = static_cast<int>(r.U32());
        }
      }
      for (const auto& t : d.shape.triangles) {
        if ((t.array() < 0).any() ||
            (t.array() >= static_cast<int>(d.shape.vertices.size())).any()) {
          CorruptBody(path, "deformation " + std::to_string(i) + " has a triangle out of range");
        }
      }
      if (i > 0 && d.shape.samples.size() != body.deformations.front().shape.samples.size()) {
        CorruptBody(path, "deformation " + std::to_string(i) + " has another sample count");
      }
      const Eigen::Vector3d lo = r.Point(), hi = r.Point();
      d.shape.bounds = Box3(lo, hi);
      body.deformations.push_back(std::move(d));
    }
    body.edges.resize(r.Count(h.format_version >= 2 ? 29 : 28));
    for (DeformationEdge& e : body.edges) {
      e.a = r.U32();
      e.b = r.U32();
      e.steps = static_cast<int>(r.U32());
      e.max_step_displacement = r.F64();
      e.distance = r.F64();
      if (e.a >= n || e.b >= n || e.a >= e.b || e.steps < 1) {
        CorruptBody(path, "an edge joins deformations that are not in the library");
      }
      if (h.format_version >= 2 && r.U8() == 1) {
        const std::uint64_t count = static_cast<std::uint64_t>(e.steps) - 1;
        const std::uint64_t state_bytes = 8 * std::max<std::uint64_t>(h.num_coordinates, 1);
        if (count > r.remaining() / state_bytes) {
          throw OutOfBytes("an edge's states run past the end");
        }
        e.states.resize(count);
        for (Eigen::VectorXd& x : e.states) {
          x.resize(h.num_coordinates);
          r.F64s(x.data(), static_cast<std::size_t>(x.size()));
        }
      }
    }
    body.refused.resize(r.Count(9));
    for (RefusedEdge& e : body.refused) {
      e.a = r.U32();
      e.b = r.U32();
      const std::uint8_t reason = r.U8();
      if (e.a >= n || e.b >= n || reason > 3) CorruptBody(path, "a refused edge is malformed");
      e.reason = static_cast<EdgeRefusal>(reason);
    }
    if (r.remaining() != 0) CorruptBody(path, "bytes left over after the last record");
  } catch (const OutOfBytes& e) {
    CorruptBody(path, std::string("a record runs past its end (") + e.what() + ")");
  }
  LibraryBuildSummary& s = body.summary;
  s.kept = body.deformations.size();
  s.edges_made = body.edges.size();
  for (const RefusedEdge& e : body.refused) CountRefusal(e.reason, &s);
  return body;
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
  if (!model_) throw std::invalid_argument("a deformation library needs a model");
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
  if (deformations_.empty()) throw std::invalid_argument("the deformation library is empty");
  if (m.size() != model_->num_constraints()) {
    throw std::invalid_argument("a constraint of " + std::to_string(m.size()) +
                                " values for a model with " +
                                std::to_string(model_->num_constraints()));
  }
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
  if (a >= deformations_.size() || b >= deformations_.size()) {
    throw std::invalid_argument("deformation id out of range (the library has " +
                                std::to_string(deformations_.size()) + ")");
  }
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
  if (edge_index >= edges_.size()) {
    throw std::invalid_argument("edge index " + std::to_string(edge_index) +
                                " out of range (the library has " + std::to_string(edges_.size()) +
                                " edges)");
  }
  const DeformationEdge& edge = edges_[edge_index];
  if (from != edge.a && from != edge.b) {
    throw std::invalid_argument("deformation " + std::to_string(from) + " is not an end of edge " +
                                std::to_string(edge_index));
  }
  if (&solver.model() != model_.get() &&
      solver.model().ParameterText() != model_->ParameterText()) {
    throw std::invalid_argument("EdgeStates needs a solver for the library's model");
  }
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

LibraryBuildSummary DeformationLibrary::Grow(
    const LibraryBuildOptions& options,
    const std::function<void(const LibraryBuildProgress&)>& progress) {
  if (options.samples < 0) throw std::invalid_argument("samples must be 0 or more");
  if (options.neighbors < 0) throw std::invalid_argument("neighbors must be 0 or more");
  if (options.jobs < 1) throw std::invalid_argument("jobs must be 1 or more");
  if (!(options.max_step_displacement > 0.0)) {
    throw std::invalid_argument("max_step_displacement must be more than 0 m");
  }
  const bool fresh = deformations_.empty() && samples_drawn_ == 0;
  if (!fresh && !SameFixedOptions(options, options_)) {
    throw std::invalid_argument(
        "growing a library needs the seed, step displacement and solver options it was built "
        "with (seed " +
        std::to_string(options_.seed) + ", max step " +
        std::to_string(options_.max_step_displacement) + " m)");
  }
  const int keep_samples = fresh ? 0 : options_.samples;
  options_ = options;
  options_.samples = keep_samples + options.samples;

  const auto start = Clock::now();
  LibraryBuildSummary added;
  const ElasticModel& model = *model_;
  const auto& parameters = model.constraint_parameters();
  const ConstraintSequence sequence(parameters, options_.seed);
  const int branches = NumBranches(model);
  const int jobs = options.jobs;
  std::vector<EquilibriumSolver> solvers;
  solvers.reserve(jobs);
  for (int j = 0; j < jobs; ++j) solvers.emplace_back(model, options_.solver);
  auto report = [&progress](const char* phase, std::size_t done, std::size_t total,
                            Clock::time_point since) {
    if (progress) progress(LibraryBuildProgress{phase, done, total, SecondsSince(since)});
  };

  // Phase 1: minimise every (sample, branch), wave by wave (§4.3 node generation, without the
  // placements: those are the roadmap's).
  enum class Outcome { kKept, kUnstable, kInadmissible, kNotConverged };
  struct Trial {
    Outcome outcome = Outcome::kNotConverged;
    Eigen::VectorXd m;
    EquilibriumResult result;
  };
  const std::uint64_t first = samples_drawn_;
  const std::uint64_t last = first + static_cast<std::uint64_t>(options.samples);
  const std::size_t total_trials = static_cast<std::size_t>(options.samples) * branches;
  const auto phase_start = Clock::now();
  std::size_t trials_done = 0;
  for (std::uint64_t wave_begin = first; wave_begin < last;) {
    const std::uint64_t wave_end = std::min(last, (wave_begin / kWaveSamples + 1) * kWaveSamples);
    const std::size_t count = static_cast<std::size_t>(wave_end - wave_begin) * branches;
    std::vector<Trial> trials(count);
    ParallelFor(
        count, jobs,
        [&](std::size_t t, int worker) {
          EquilibriumSolver& solver = solvers[worker];
          Trial& trial = trials[t];
          const int branch = static_cast<int>(t % branches);
          trial.m = sequence.Sample(wave_begin + t / branches);
          trial.result = solver.Solve(trial.m, BranchGuess(model, trial.m, branch));
          if (!trial.result.converged() || !trial.result.stable) {
            // The cold start failed or fell on a saddle: follow the straight constraint line from
            // the nearest deformation of this branch kept in an earlier wave (Fig. 4
            // continuation), which tracks a stable equilibrium as long as one exists on the way.
            const Deformation* nearest = nullptr;
            double best = std::numeric_limits<double>::infinity();
            for (const Deformation& d : deformations_) {
              if (d.branch != branch) continue;
              const double dist = ScaledConstraintDistance(parameters, trial.m, d.m);
              if (dist < best) {
                best = dist;
                nearest = &d;
              }
            }
            if (nearest != nullptr) {
              ContinuationOptions co = options_.continuation;
              co.steps = std::clamp(static_cast<int>(std::ceil(std::sqrt(best) / kRetryStep)), 1,
                                    kRetryMaxSteps);
              const ContinuationResult walk =
                  FollowConstraintPath(solver, nearest->m, nearest->x, trial.m, co);
              if (walk.status == ContinuationResult::Status::kOk) {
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
        },
        [&](std::size_t done) {
          report("deformations", trials_done + done, total_trials, phase_start);
        });
    trials_done += count;
    // Keep in (sample, branch) order; a branch guess that fell onto a lower branch's equilibrium
    // of the same sample is a duplicate.
    for (std::size_t t = 0; t < count; ++t) {
      Trial& trial = trials[t];
      switch (trial.outcome) {
        case Outcome::kNotConverged:
          ++added.rejected_not_converged;
          continue;
        case Outcome::kUnstable:
          ++added.rejected_unstable;
          continue;
        case Outcome::kInadmissible:
          ++added.rejected_inadmissible;
          continue;
        case Outcome::kKept:
          break;
      }
      Deformation d;
      d.id = static_cast<DeformationId>(deformations_.size());
      d.sample = wave_begin + t / branches;
      d.branch = static_cast<int>(t % branches);
      d.m = std::move(trial.m);
      d.x = std::move(trial.result.x);
      d.energy = trial.result.energy;
      d.strains = trial.result.strains;
      d.shape = model.ComputeShape(d.x);
      d.grasp = model.ComputeGraspFrames(d.m);
      bool duplicate = false;
      for (auto it = deformations_.rbegin(); it != deformations_.rend() && it->sample == d.sample;
           ++it) {
        if (DeformationDistance(it->shape, d.shape) <
            kDuplicateFraction * options_.max_step_displacement) {
          duplicate = true;
          break;
        }
      }
      if (duplicate) {
        ++added.rejected_duplicate;
        continue;
      }
      deformations_.push_back(std::move(d));
      ++added.kept;
    }
    wave_begin = wave_end;
  }
  samples_drawn_ = last;
  added.samples = options.samples;
  adjacency_.resize(deformations_.size());

  // Phase 2: the K nearest of every deformation by d_d (§4.3 node connection); pairs already
  // tried (made or refused) are not tried again.
  std::vector<std::pair<DeformationId, DeformationId>> candidates;
  if (options.neighbors > 0 && deformations_.size() > 1) {
    std::vector<const Shape*> shapes;
    shapes.reserve(deformations_.size());
    for (const Deformation& d : deformations_) shapes.push_back(&d.shape);
    const DeformationIndex index(shapes);
    std::vector<std::vector<std::pair<std::uint32_t, double>>> nearest(deformations_.size());
    const auto neighbors_start = Clock::now();
    ParallelFor(
        deformations_.size(), jobs,
        [&](std::size_t i, int) {
          nearest[i] = index.Nearest(deformations_[i].shape, options.neighbors,
                                     static_cast<std::int64_t>(i));
        },
        [&](std::size_t done) {
          report("neighbors", done, deformations_.size(), neighbors_start);
        });
    std::vector<std::pair<DeformationId, DeformationId>> tried;
    tried.reserve(edges_.size() + refused_.size());
    for (const DeformationEdge& e : edges_) tried.emplace_back(e.a, e.b);
    for (const RefusedEdge& e : refused_) tried.emplace_back(e.a, e.b);
    std::sort(tried.begin(), tried.end());
    for (std::size_t i = 0; i < nearest.size(); ++i) {
      for (const auto& [j, dist] : nearest[i]) {
        const DeformationId a = static_cast<DeformationId>(i);
        const std::pair<DeformationId, DeformationId> pair{std::min(a, j), std::max(a, j)};
        if (!std::binary_search(tried.begin(), tried.end(), pair)) candidates.push_back(pair);
      }
    }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
  }

  // Phase 3: verify every candidate by walking it (§4.3 local planner, deformation half).
  std::vector<EdgeCheck> checks(candidates.size());
  const auto edges_start = Clock::now();
  ParallelFor(
      candidates.size(), jobs,
      [&](std::size_t c, int worker) {
        checks[c] = ConnectDeformations(candidates[c].first, candidates[c].second, solvers[worker]);
      },
      [&](std::size_t done) { report("edges", done, candidates.size(), edges_start); });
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

  summary_.samples += added.samples;
  summary_.kept += added.kept;
  summary_.rejected_unstable += added.rejected_unstable;
  summary_.rejected_inadmissible += added.rejected_inadmissible;
  summary_.rejected_not_converged += added.rejected_not_converged;
  summary_.rejected_duplicate += added.rejected_duplicate;
  summary_.edges_made += added.edges_made;
  summary_.edges_refused_jump += added.edges_refused_jump;
  summary_.edges_refused_unstable += added.edges_refused_unstable;
  summary_.edges_refused_inadmissible += added.edges_refused_inadmissible;
  summary_.edges_refused_not_converged += added.edges_refused_not_converged;
  summary_.seconds += added.seconds;
  return added;
}

// ---- Serialisation ----

std::string DeformationLibrary::Serialize(std::uint32_t version) const {
  if (version < kOldestFormatVersion || version > kFormatVersion) {
    throw std::invalid_argument(
        "this deformd writes library format versions " + std::to_string(kOldestFormatVersion) +
        " to " + std::to_string(kFormatVersion) + ", not " + std::to_string(version));
  }
  ByteWriter body;
  WriteOptions(options_, samples_drawn_, &body);
  WriteCounts(summary_, &body);
  body.U64(deformations_.size());
  const std::vector<Eigen::Vector3i>* previous_triangles = nullptr;
  for (const Deformation& d : deformations_) {
    body.U64(d.sample);
    body.U32(static_cast<std::uint32_t>(d.branch));
    body.Vector(d.m);
    body.Vector(d.x);
    body.F64(d.energy);
    body.F64(d.strains.max_stretch);
    body.F64(d.strains.max_curvature);
    body.F64(d.strains.stretch_limit);
    body.F64(d.strains.curvature_limit);
    body.Isometry(d.grasp.X_OA1);
    body.Isometry(d.grasp.X_OA2);
    body.U64(d.shape.samples.size());
    for (const auto& p : d.shape.samples) body.Point(p);
    // Plates mesh their surface samples: then the vertices are not stored twice.
    const bool vertices_are_samples = d.shape.vertices == d.shape.samples;
    body.U8(vertices_are_samples ? 1 : 0);
    if (!vertices_are_samples) {
      body.U64(d.shape.vertices.size());
      for (const auto& p : d.shape.vertices) body.Point(p);
    }
    // Meshes of one model usually share their triangles: store them once in a run.
    const bool same = previous_triangles != nullptr && *previous_triangles == d.shape.triangles;
    body.U8(same ? 1 : 0);
    if (!same) {
      body.U64(d.shape.triangles.size());
      for (const auto& t : d.shape.triangles) {
        body.U32(static_cast<std::uint32_t>(t[0]));
        body.U32(static_cast<std::uint32_t>(t[1]));
        body.U32(static_cast<std::uint32_t>(t[2]));
      }
    }
    previous_triangles = &d.shape.triangles;
    body.Point(d.shape.bounds.min());
    body.Point(d.shape.bounds.max());
  }
  body.U64(edges_.size());
  for (const DeformationEdge& e : edges_) {
    body.U32(e.a);
    body.U32(e.b);
    body.U32(static_cast<std::uint32_t>(e.steps));
    body.F64(e.max_step_displacement);
    body.F64(e.distance);
    if (version >= 2) {
      const bool stored = e.states_stored();
      body.U8(stored ? 1 : 0);
      if (stored) {
        for (const Eigen::VectorXd& x : e.states) {
          body.F64s(x.data(), static_cast<std::size_t>(x.size()));
        }
      }
    }
  }
  body.U64(refused_.size());
  for (const RefusedEdge& e : refused_) {
    body.U32(e.a);
    body.U32(e.b);
    body.U8(static_cast<std::uint8_t>(e.reason));
  }

  ByteWriter file;
  file.bytes().append(kMagic, sizeof kMagic);
  file.U32(version);
  const std::string text = model_->ParameterText();
  file.Text(model_->type());
  file.Text(text);
  file.U64(HashBytes(text));
  file.U32(static_cast<std::uint32_t>(model_->num_constraints()));
  file.U32(static_cast<std::uint32_t>(model_->num_coordinates()));
  file.U64(body.bytes().size());
  file.U64(HashBytes(body.bytes()));
  file.U64(HashBytes(file.bytes()));
  file.bytes().append(body.bytes());
  return std::move(file.bytes());
}

void DeformationLibrary::Save(const std::string& path, WriteFault fault) const {
  WriteFileAtomically(path, Serialize(), fault);
}

DeformationLibrary DeformationLibrary::Load(const std::string& path,
                                            std::shared_ptr<const ElasticModel> model) {
  return Parse(ReadWholeFile(path), path, std::move(model));
}

DeformationLibrary DeformationLibrary::Parse(const std::string& bytes, const std::string& path,
                                             std::shared_ptr<const ElasticModel> model) {
  DeformationLibrary library(std::move(model));
  Header h;
  const std::size_t body_start = ReadHeader(bytes, path, &h);
  CheckObject(h, *library.model_, path);
  Body body = DecodeBody(std::string_view(bytes).substr(body_start), h, path);
  library.options_ = body.options;
  library.samples_drawn_ = body.samples_drawn;
  library.summary_ = body.summary;
  library.deformations_ = std::move(body.deformations);
  library.edges_ = std::move(body.edges);
  library.refused_ = std::move(body.refused);
  library.RebuildAdjacency();
  return library;
}

LibraryFileInfo ReadLibraryInfo(const std::string& path) {
  const std::string bytes = ReadWholeFile(path);
  Header h;
  const std::size_t body_start = ReadHeader(bytes, path, &h);
  const Body body = DecodeBody(std::string_view(bytes).substr(body_start), h, path);
  LibraryFileInfo info;
  info.format_version = h.format_version;
  info.model_type = h.model_type;
  info.parameter_text = h.parameter_text;
  info.parameter_hash = h.parameter_hash;
  info.file_bytes = bytes.size();
  info.num_constraints = static_cast<int>(h.num_constraints);
  info.num_coordinates = static_cast<int>(h.num_coordinates);
  info.options = body.options;
  info.summary = body.summary;
  info.num_deformations = body.deformations.size();
  info.num_edges = body.edges.size();
  return info;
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
