// The baseline a practitioner would build without deformd: OMPL's PRM or LazyPRM over constraint
// values × placement, a state validity checker that solves the equilibrium on demand (warm-started
// from the nearest state already solved) and the same collision checker and map as deformd.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "deformd/planner/world.h"
#include "path_quality.h"

namespace deformd::bench {

enum class OmplPlannerKind { kLazyPrm, kPrm };
const char* ToString(OmplPlannerKind kind);

struct OmplProblem {
  const planner::ElasticModel* model = nullptr;        // @pre not null; outlives the run.
  planner::SolverOptions solver;                       // the deformd library's solver settings.
  const planner::CollisionChecker* checker = nullptr;  // @pre not null; thread-safe.
  planner::PlacementBounds bounds;  // translation sampled in `origin`, rpy in [rpy_min, rpy_max].
  double check_step = 0.005;        // m, largest surface move between two checks on a motion.
  Eigen::VectorXd start_m, goal_m;
  planner::Pose start_X_WO = planner::Pose::Identity(), goal_X_WO = planner::Pose::Identity();
};

struct OmplRunResult {
  bool solved = false;
  std::string status;               // OMPL's PlannerStatus as text, or why the run could not start.
  double seconds = 0.0;             // wall time of solve(), setup excluded.
  std::size_t validity_checks = 0;  // states the validity checker was asked about.
  std::size_t equilibria = 0;       // minimisations run.
  std::size_t collision_checks = 0;
  std::size_t motions_checked = 0;
  // Outcomes of the equilibria evaluated (states and motion steps): not converged, unstable or
  // inadmissible; a surface point outside the workspace; in collision; valid.
  std::size_t refused_equilibrium = 0, refused_workspace = 0, refused_collision = 0;
  std::size_t valid_states = 0;
  std::size_t roadmap_vertices = 0;
  std::size_t roadmap_edges = 0;
  // The solution as OMPL interpolates it (constraint values, translation and roll-pitch-yaw
  // linear between its states); empty when unsolved.
  // With each waypoint's shape as OMPL judged it (the equilibrium a motion from there starts
  // from), the guide of MeasurePath.
  std::vector<PathMotion> path;
  Eigen::VectorXd path_start_x;  // the start's, as OMPL solved it; empty when not found.
};

// Solves `problem` with OMPL's `kind` planner within `seconds` of wall time (time to the first
// solution: the objective's cost threshold is infinite). The space is a compound of
// RealVectorStateSpace(k) over the constraint ranges, RealVectorStateSpace(3) over the origin box
// and, when the orientation bounds are not a single value, RealVectorStateSpace over the free
// roll-pitch-yaw angles: the space deformd samples placements in. Start and goal widen the bounds
// when they lie outside. Validity: equilibrium converged, stable (Definition 3), admissible
// (Definition 4), every surface point in the workspace, no collision. Motions are checked at
// steps that move no surface sample more than check_step (halving the step where one does).
// @throws std::invalid_argument when the problem's pointers are null or sizes do not match.
OmplRunResult RunOmplBaseline(OmplPlannerKind kind, const OmplProblem& problem, double seconds);

// One OMPL planner kept across queries and map updates, as a service would keep it: the first
// Solve grows its roadmap from nothing; after ChangeMap, LazyPRM keeps every vertex and edge and
// forgets their validity (LazyPRM::clearValidity), and the next Solve answers the same query on
// the new map (the query's start and goal stay in the roadmap; OMPL's earlier solution is
// dropped from the problem definition first).
class KeptOmplPlanner {
 public:
  // @throws std::invalid_argument as RunOmplBaseline. `problem` is copied; its checker and model
  // must outlive this planner.
  KeptOmplPlanner(OmplPlannerKind kind, const OmplProblem& problem);
  ~KeptOmplPlanner();
  KeptOmplPlanner(const KeptOmplPlanner&) = delete;
  KeptOmplPlanner& operator=(const KeptOmplPlanner&) = delete;

  // Time to the first solution within `seconds` of wall time; the counters are this call's.
  OmplRunResult Solve(double seconds);

  // From now on states are checked against `checker` (@pre not null, outlives this planner), and
  // every vertex's and edge's validity is unknown again. Returns the seconds clearValidity took.
  // @throws std::logic_error for PRM, whose roadmap holds only what it checked on the old map.
  double ChangeMap(const planner::CollisionChecker* checker);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Seeds OMPL's global random generator; call once, before the first run.
void SeedOmpl(std::uint64_t seed);

}  // namespace deformd::bench
