// The deformations a roadmap places and the quasi-static paths between them (§4.3 local planner,
// deformation half): the library's deformations and edges, plus the deformations of queries'
// starts and goals joined to the library by verified continuations. Environment-independent.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner {

// One deformation a roadmap node may carry, in the object frame O.
struct RoadmapDeformation {
  Eigen::VectorXd m;                 // constraint values.
  Eigen::VectorXd x;                 // equilibrium state.
  Shape shape;                       // in O.
  double radius = 0.0;               // m, ShapeRadius(shape).
  std::int64_t library_id = -1;      // its DeformationId, or -1 for a query's deformation.
  std::uint64_t shape_key = 0;       // CollisionChecker cache key, unique in the process.
  std::vector<std::uint32_t> paths;  // indices of the deformation paths that touch it.
};

// A quasi-static path between deformations a and b, stored from a to b and discretised so that no
// surface sample or mesh vertex moves more than `max_step` between consecutive states.
struct DeformationPath {
  std::uint32_t a = 0, b = 0;
  std::int64_t library_edge = -1;   // index in the library's edges(), or -1 (a query continuation).
  double distance = 0.0;            // d_d(a, b), m.
  bool prepared = false;            // states below are filled (valid or not).
  bool valid = false;               // every state converged, stable, admissible, steps <= max_step.
  std::vector<Eigen::VectorXd> m;   // constraint values, m.front() = a's, m.back() = b's.
  std::vector<Eigen::VectorXd> x;   // states.
  std::vector<Shape> shapes;        // in O.
  std::vector<std::uint64_t> keys;  // shape keys; the ends reuse a's and b's keys.
  double length = 0.0;              // sum of the largest sample moves between states, m.
};

// A fresh block of 2^32 CollisionChecker shape keys, distinct from every other block in the
// process.
std::uint64_t NewShapeKeyBlock();

// The largest distance (m) between corresponding samples and mesh vertices of two shapes of one
// model.
double LargestPointMove(const Shape& a, const Shape& b);

class DeformationSet {
 public:
  // Takes every library deformation (index = DeformationId) and edge; paths are discretised lazily.
  // `max_step` (m) bounds the surface motion between two states of a path. The library must outlive
  // the set. @throws std::invalid_argument when max_step <= 0.
  DeformationSet(const DeformationLibrary& library, double max_step);

  const DeformationLibrary& library() const { return library_; }
  const ElasticModel& model() const { return library_.model(); }
  double max_step() const { return max_step_; }
  std::size_t size() const { return deformations_.size(); }
  std::size_t num_library() const { return num_library_; }
  const RoadmapDeformation& at(std::uint32_t i) const { return deformations_[i]; }
  std::size_t num_paths() const { return paths_.size(); }
  const DeformationPath& path(std::uint32_t i) const { return paths_[i]; }

  // The deformation at the other end of path `p` from `from`.
  std::uint32_t Other(std::uint32_t p, std::uint32_t from) const {
    return paths_[p].a == from ? paths_[p].b : paths_[p].a;
  }

  // Fills path `p`'s states (once; the result is cached): a library edge's by EdgeStates, a query
  // join's by continuation. @returns its validity.
  bool Prepare(std::uint32_t p, EquilibriumSolver& solver);

  // Adds a query's deformation (converged, stable, admissible state x at m). @returns its index.
  std::uint32_t AddQueryDeformation(const Eigen::VectorXd& m, const Eigen::VectorXd& x);

  // The path joining query deformation q to library deformation e (the existing one, or a new
  // one not walked yet: Prepare walks it the first time an edge needs it, so a query pays only for
  // the joins its search tries). @returns its index.
  std::int64_t AddQueryJoin(std::uint32_t q, std::uint32_t e);

  // Joins query deformation q to library deformation e now (AddQueryJoin, then Prepare): by
  // continuation along the straight line of constraints, valid only when it arrives on e's branch
  // (end shape within max_step of e's). @returns the path's validity.
  bool ConnectQueryDeformation(std::uint32_t q, std::uint32_t e, EquilibriumSolver& solver);

  // Re-adds a query path saved earlier (states from a to b, verified when it was made; none for a
  // path that was not walked, which stays to be walked).
  void RestoreQueryPath(std::uint32_t a, std::uint32_t b, std::vector<Eigen::VectorXd> m,
                        std::vector<Eigen::VectorXd> x);

  // Fills library path `p` with states saved earlier from a walk of it (m and x from p's a to b).
  // @throws std::invalid_argument when p is not a library path or the states do not match its
  // ends.
  void RestoreLibraryPath(std::uint32_t p, std::vector<Eigen::VectorXd> m,
                          std::vector<Eigen::VectorXd> x);

  // Bytes the deformations (states, shapes) and the walked paths hold: the roadmap's cache of
  // what the library's edges and the queries' joins look like (allocator overhead estimated).
  std::size_t MemoryBytes() const;

  // Forgets the states and shapes of every walked path (Prepare walks a valid one again, to the
  // same states, when an edge needs it); a path known invalid stays known so.
  void DropWalkedStates();

  // Library deformations ordered by constraint distance to m (each parameter scaled by its range).
  std::vector<std::uint32_t> NearestLibraryByConstraint(const Eigen::VectorXd& m,
                                                        std::size_t count) const;

 private:
  std::uint32_t AddPath(DeformationPath path);
  // Fills a query join's states by continuation. @returns its validity.
  bool WalkQueryJoin(DeformationPath* path, EquilibriumSolver& solver);
  bool Refine(DeformationPath* path, EquilibriumSolver& solver) const;

  const DeformationLibrary& library_;
  double max_step_;
  std::size_t num_library_ = 0;
  std::uint64_t key_block_ = 0;
  std::uint64_t next_key_ = 0;
  std::vector<RoadmapDeformation> deformations_;
  std::vector<DeformationPath> paths_;
};

}  // namespace deformd::planner
