// The deformation library: the environment-independent half of the roadmap (DESIGN.md §1, §4).
// Deformations (stable, admissible equilibria) and the deformation edges between near ones, with
// everything the roadmap needs later, computed once per object and kept in a file.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner {

using DeformationId = std::uint32_t;

struct Deformation {
  DeformationId id = 0;
  Eigen::VectorXd m;     // constraint values.
  Eigen::VectorXd x;     // equilibrium state.
  double energy = 0.0;   // J.
  StrainReport strains;
  Shape shape;           // in O.
  GraspFrames grasp;
};

// A verified quasi-static deformation path between two deformations: the straight line in
// constraint space, walked in `steps` steps (§4.3 local planner, deformation half).
struct DeformationEdge {
  DeformationId a = 0;
  DeformationId b = 0;
  int steps = 0;
  double max_step_displacement = 0.0;  // m, largest surface-sample move between two steps.
  double distance = 0.0;               // d_d(a, b), m.
};

struct LibraryBuildOptions {
  int samples = 500;        // constraint samples to minimise.
  int neighbors = 10;       // K nearest by d_d tried for deformation edges.
  int jobs = 1;             // worker threads; results do not depend on it.
  std::uint64_t seed = 1;   // scrambles the low-discrepancy sequence.
  double max_step_displacement = 0.005;  // m, target surface move per continuation step.
};

struct LibraryBuildProgress {
  const char* phase = "";  // "deformations" or "edges".
  std::size_t done = 0;
  std::size_t total = 0;
};

struct LibraryBuildSummary {
  std::size_t kept = 0, rejected_unstable = 0, rejected_inadmissible = 0, rejected_not_converged = 0;
  std::size_t edges_made = 0, edges_refused_jump = 0, edges_refused_unstable = 0,
              edges_refused_inadmissible = 0, edges_refused_not_converged = 0;
  double seconds = 0.0;
};

class DeformationLibrary {
 public:
  explicit DeformationLibrary(std::shared_ptr<const ElasticModel> model);

  const ElasticModel& model() const { return *model_; }
  std::shared_ptr<const ElasticModel> shared_model() const { return model_; }
  const std::vector<Deformation>& deformations() const { return deformations_; }
  const std::vector<DeformationEdge>& edges() const { return edges_; }
  std::size_t num_deformations() const { return deformations_.size(); }
  std::size_t num_edges() const { return edges_.size(); }

  // Indices into edges() of the edges that touch deformation `id`.
  const std::vector<std::uint32_t>& edges_of(DeformationId id) const { return adjacency_[id]; }

  // Reproduces, deterministically, every state along edge `edge_index` walked from deformation
  // `from` (one of its ends): states.front() is `from`'s state, states.back() the other end's.
  // @returns false when the walk cannot be reproduced (never for an edge the library made).
  bool EdgeStates(std::uint32_t edge_index, DeformationId from, EquilibriumSolver& solver,
                  std::vector<Eigen::VectorXd>* states) const;

  // The deformation whose constraint is nearest m (scaled by each parameter's range), for warm starts.
  DeformationId NearestByConstraint(const Eigen::VectorXd& m) const;

  // Adds `options.samples` more deformations and their edges (growth; the sequence continues).
  LibraryBuildSummary Grow(const LibraryBuildOptions& options,
                           const std::function<void(const LibraryBuildProgress&)>& progress = {});

  // Writes the library to `path` safely (temporary file in the same folder, flush, rename).
  // @throws std::runtime_error with a message naming the path and the cause.
  void Save(const std::string& path) const;

  // Loads a library for `model`. @throws std::runtime_error naming what is wrong: another format
  // version, another object's parameters, a truncated file, a corrupt body.
  static DeformationLibrary Load(const std::string& path, std::shared_ptr<const ElasticModel> model);

 private:
  std::shared_ptr<const ElasticModel> model_;
  std::vector<Deformation> deformations_;
  std::vector<DeformationEdge> edges_;
  std::vector<std::vector<std::uint32_t>> adjacency_;
  std::uint64_t samples_drawn_ = 0;
};

// Builds a library from nothing.
DeformationLibrary BuildLibrary(std::shared_ptr<const ElasticModel> model,
                                const LibraryBuildOptions& options,
                                const std::function<void(const LibraryBuildProgress&)>& progress = {},
                                LibraryBuildSummary* summary = nullptr);

}  // namespace deformd::planner
