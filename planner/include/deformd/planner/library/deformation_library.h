// The deformation library: the environment-independent half of the roadmap (DESIGN.md §1, §4).
// Deformations (stable, admissible equilibria) and the deformation edges between near ones, with
// everything the roadmap needs later, computed once per object and kept in a file.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/library/library_file.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner {

using DeformationId = std::uint32_t;

struct Deformation {
  DeformationId id = 0;
  std::uint64_t sample = 0;  // index in the constraint sequence that produced m.
  int branch = 0;            // which initial guess (equilibrium branch) it was minimised from.
  Eigen::VectorXd m;         // constraint values.
  Eigen::VectorXd x;         // equilibrium state.
  double energy = 0.0;       // J.
  StrainReport strains;
  Shape shape;  // in O.
  GraspFrames grasp;
};

// A verified quasi-static deformation path between two deformations: the straight line in
// constraint space, walked in `steps` steps (§4.3 local planner, deformation half). The walk's
// intermediate states are kept (the library is the offline step: a roadmap then places and checks
// them without solving an equilibrium). A library read from a version 1 file has none: EdgeStates
// recomputes them with the same solver settings, steps and warm start, bit for bit the same.
struct DeformationEdge {
  DeformationId a = 0;  // a < b; the walk is computed from a to b.
  DeformationId b = 0;
  int steps = 0;
  double max_step_displacement = 0.0;  // m, largest surface-sample move between two steps.
  double distance = 0.0;               // d_d(a, b), m.
  // The steps - 1 states strictly between a's and b's, from a to b; empty when not stored.
  std::vector<Eigen::VectorXd> states;
  // Whether `states` holds the walk (an edge of one step has no state between its ends).
  bool states_stored() const { return states.size() + 1 == static_cast<std::size_t>(steps); }
};

// Why the walk between two deformations was refused.
enum class EdgeRefusal : std::uint8_t {
  kBranchJump = 0,    // a step (or the end) jumped to another equilibrium branch.
  kUnstable = 1,      // a step lost stability (Definition 3).
  kInadmissible = 2,  // a step left the elastic limits (Definition 4).
  kNotConverged = 3,  // a step's minimisation did not converge.
};
const char* EdgeRefusalName(EdgeRefusal reason);

struct RefusedEdge {
  DeformationId a = 0;
  DeformationId b = 0;
  EdgeRefusal reason = EdgeRefusal::kNotConverged;
};

// The outcome of trying to join two deformations.
struct EdgeCheck {
  bool made = false;
  DeformationEdge edge;                             // valid when made.
  EdgeRefusal reason = EdgeRefusal::kNotConverged;  // valid when !made.
};

struct LibraryBuildOptions {
  int samples = 500;       // constraint samples to minimise (each tried on every branch).
  int neighbors = 10;      // K nearest by d_d tried for deformation edges.
  int jobs = 1;            // worker threads; results do not depend on it.
  std::uint64_t seed = 1;  // scrambles the low-discrepancy sequence.
  double max_step_displacement = 0.005;  // m, largest surface move allowed per continuation step.
  SolverOptions solver;                  // used for every minimisation, and kept in the file.
  // jump_factor and max_jump of the walks along edges; `steps` is chosen per edge.
  ContinuationOptions continuation;
  // Keep each new edge's intermediate states (in memory and in the file): a roadmap then checks the
  // edge without solving. They cost steps x coordinates doubles per edge (the pipe's 30-sample
  // library: 29.5 MB); without them the first use of an edge in a process walks it again.
  bool keep_edge_states = true;
};

struct LibraryBuildProgress {
  const char* phase = "";  // "deformations", "neighbors" or "edges".
  std::size_t done = 0;
  std::size_t total = 0;
  double seconds = 0.0;  // since this phase started.
};

struct LibraryBuildSummary {
  std::size_t samples = 0;  // constraint samples drawn (each tried on every branch).
  std::size_t kept = 0, rejected_unstable = 0, rejected_inadmissible = 0,
              rejected_not_converged = 0;
  std::size_t rejected_duplicate = 0;  // a branch guess that fell onto an already kept equilibrium.
  std::size_t edges_made = 0, edges_refused_jump = 0, edges_refused_unstable = 0,
              edges_refused_inadmissible = 0, edges_refused_not_converged = 0;
  double seconds = 0.0;  // wall time of the build (never stored: files stay reproducible).
};

// What a library file says about itself, read without the object's model.
struct LibraryFileInfo {
  std::uint32_t format_version = 0;
  std::string model_type;
  std::string parameter_text;
  std::uint64_t parameter_hash = 0;
  std::uint64_t file_bytes = 0;
  int num_constraints = 0, num_coordinates = 0;
  LibraryBuildOptions options;  // as built (jobs is always 1 here: it is not stored).
  LibraryBuildSummary summary;  // totals over the build and every growth; seconds = 0.
  std::size_t num_deformations = 0, num_edges = 0;
};

class DeformationLibrary {
 public:
  // Version 2 keeps every edge's intermediate states; version 1 files (without them) still load.
  static constexpr std::uint32_t kFormatVersion = 2;
  static constexpr std::uint32_t kOldestFormatVersion = 1;

  explicit DeformationLibrary(std::shared_ptr<const ElasticModel> model);

  const ElasticModel& model() const { return *model_; }
  std::shared_ptr<const ElasticModel> shared_model() const { return model_; }
  const std::vector<Deformation>& deformations() const { return deformations_; }
  const std::vector<DeformationEdge>& edges() const { return edges_; }
  const std::vector<RefusedEdge>& refused_edges() const { return refused_; }
  std::size_t num_deformations() const { return deformations_.size(); }
  std::size_t num_edges() const { return edges_.size(); }
  // The options the library was built with (jobs as last used).
  const LibraryBuildOptions& build_options() const { return options_; }
  // Totals over the build and every growth (seconds: this process's builds only).
  const LibraryBuildSummary& summary() const { return summary_; }

  // Bytes the edges' stored intermediate states take in memory (the file takes about as much).
  std::size_t edge_state_bytes() const;
  // Forgets every edge's stored states: a roadmap then walks an edge again (deterministically, the
  // same states) the first time it uses it. For a library whose walks would be too large to keep.
  void DropEdgeStates();

  // Indices into edges() of the edges that touch deformation `id`.
  const std::vector<std::uint32_t>& edges_of(DeformationId id) const { return adjacency_[id]; }

  // Every state along edge `edge_index` walked from deformation `from` (one of its ends):
  // states.front() is `from`'s state, states.back() the other end's, steps + 1 states in all. The
  // stored states when the edge has them, else the walk reproduced deterministically. `solver` must
  // be for this library's model and have the library's solver options (build_options().solver), or
  // the walk could differ from the verified one.
  // @returns false when the walk cannot be reproduced (never for an edge the library made).
  // @throws std::invalid_argument for an edge index out of range, `from` not an end of the edge,
  // or a solver for another model or with other options.
  bool EdgeStates(std::uint32_t edge_index, DeformationId from, EquilibriumSolver& solver,
                  std::vector<Eigen::VectorXd>* states) const;

  // Walks the straight constraint line from deformation `a` to `b` (§4.3 local planner), choosing
  // the step count so that no surface sample moves more than max_step_displacement per step, and
  // checks that the walk ends on `b` itself and not on another equilibrium at b's constraint.
  // Does not change the library. @throws std::invalid_argument for an id out of range.
  EdgeCheck ConnectDeformations(DeformationId a, DeformationId b, EquilibriumSolver& solver) const;

  // The deformation whose constraint is nearest m (scaled by each parameter's range; ties to the
  // lower id), for warm starts. @throws std::invalid_argument when the library is empty or m has
  // the wrong size.
  DeformationId NearestByConstraint(const Eigen::VectorXd& m) const;

  // Adds `options.samples` more constraint samples (the sequence continues where it stopped), the
  // deformations kept from them, and the edges from every deformation to its K nearest not tried
  // before. The first call on an empty library fixes seed, max_step_displacement, solver and
  // continuation options; later calls must pass the same. @throws std::invalid_argument when they
  // differ or when samples < 0, neighbors < 0, jobs < 1 or max_step_displacement <= 0.
  LibraryBuildSummary Grow(const LibraryBuildOptions& options,
                           const std::function<void(const LibraryBuildProgress&)>& progress = {});

  // The library as the bytes of its file: format version kFormatVersion, or `version` 1 (no edge
  // states, for an older deformd). @throws std::invalid_argument for a version it cannot write.
  std::string Serialize(std::uint32_t version = kFormatVersion) const;

  // Writes the library to `path` safely (temporary file in the same folder, flush, rename).
  // @throws std::runtime_error with a message naming the path and the cause.
  void Save(const std::string& path, WriteFault fault = WriteFault::kNone) const;

  // Loads a library for `model`. @throws std::runtime_error naming what is wrong: another format
  // version, another object's parameters, a truncated file, a corrupt body.
  static DeformationLibrary Load(const std::string& path,
                                 std::shared_ptr<const ElasticModel> model);
  // The same from bytes already in memory; `path` only names the source in messages.
  static DeformationLibrary Parse(const std::string& bytes, const std::string& path,
                                  std::shared_ptr<const ElasticModel> model);

 private:
  void RebuildAdjacency();

  std::shared_ptr<const ElasticModel> model_;
  LibraryBuildOptions options_;
  LibraryBuildSummary summary_;
  std::vector<Deformation> deformations_;
  std::vector<DeformationEdge> edges_;
  std::vector<RefusedEdge> refused_;
  std::vector<std::vector<std::uint32_t>> adjacency_;
  std::uint64_t samples_drawn_ = 0;
};

// Builds a library from nothing.
DeformationLibrary BuildLibrary(
    std::shared_ptr<const ElasticModel> model, const LibraryBuildOptions& options,
    const std::function<void(const LibraryBuildProgress&)>& progress = {},
    LibraryBuildSummary* summary = nullptr);

// Reads what a library file says about itself (header, options, totals) and checks it whole
// (version, length, checksum) without the object's model. @throws std::runtime_error as Load does,
// except for the object check.
LibraryFileInfo ReadLibraryInfo(const std::string& path);

}  // namespace deformd::planner
