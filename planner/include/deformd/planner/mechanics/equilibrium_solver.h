// Stable equilibria of an ElasticModel under an actuator constraint (Definition 3), and
// continuation along a path of constraints with the paper's Fig. 4 extrapolation.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner {

struct SolverOptions {
  // kNewton: Newton's method with Armijo backtracking on the sparse Hessian of the free
  // coordinates, shifted by μI until its Cholesky factorisation succeeds where it is indefinite.
  // kConjugateGradient: the paper's baseline (§4.2), Polak-Ribière+ with a Wolfe line search.
  enum class Method { kNewton, kConjugateGradient };
  Method method = Method::kNewton;
  // Converged when the largest free-coordinate gradient entry is at most this times
  // (force_scale() + |energy| / length_scale()) of the model, or (Newton) when the predicted
  // decrease is below the energy's rounding error.
  double gradient_tolerance = 1e-9;
  int max_iterations = 200;  // Newton iterations; the conjugate gradient gets 200 times as many.
};

struct EquilibriumResult {
  enum class Status { kConverged, kMaxIterations, kFailed };
  Status status = Status::kFailed;
  Eigen::VectorXd x;           // the state reached (fixed coordinates as m imposes).
  double energy = 0.0;         // J.
  double gradient_norm = 0.0;  // free coordinates.
  int iterations = 0;
  bool stable = false;   // Hessian positive definite on the free coordinates (Definition 3).
  StrainReport strains;  // Definition 4.
  bool converged() const { return status == Status::kConverged; }
  bool admissible() const { return strains.admissible(); }
};

// Solves equilibria of one model. Owns a preallocated workspace, so one instance serves one thread;
// create one per thread. The model must outlive the solver.
class EquilibriumSolver {
 public:
  EquilibriumSolver(const ElasticModel& model, SolverOptions options = {});
  ~EquilibriumSolver();
  EquilibriumSolver(EquilibriumSolver&&) noexcept;
  EquilibriumSolver& operator=(EquilibriumSolver&&) noexcept;
  EquilibriumSolver(const EquilibriumSolver&) = delete;
  EquilibriumSolver& operator=(const EquilibriumSolver&) = delete;

  // Minimises the energy over the free coordinates from the warm start x0 (its fixed entries are
  // replaced by those m imposes). @pre m.size() == model.num_constraints().
  EquilibriumResult Solve(const Eigen::VectorXd& m, const Eigen::VectorXd& x0);

  // Solve from the model's InitialGuess(m).
  EquilibriumResult SolveCold(const Eigen::VectorXd& m);

  // Whether the Hessian of x on the free coordinates is positive definite (Definition 3).
  bool IsStable(const Eigen::VectorXd& x);

  const ElasticModel& model() const { return *model_; }
  const SolverOptions& options() const { return options_; }

 private:
  EquilibriumResult SolveNewton(const Eigen::VectorXd& m, Eigen::VectorXd x);
  EquilibriumResult SolveConjugateGradient(const Eigen::VectorXd& m, Eigen::VectorXd x);
  // known_stability: -1 to factorise the final Hessian, else 0/1 from a factorisation in hand.
  void Finish(EquilibriumResult* result, int known_stability);
  double GradientLimit(double energy) const;

  const ElasticModel* model_;
  SolverOptions options_;
  struct Workspace;
  std::unique_ptr<Workspace> workspace_;
};

// Outcome of following the straight line from m0 to m1 in constraint space.
struct ContinuationResult {
  // kStepTooLong: a step moved a surface sample farther than ContinuationOptions::max_step_move
  // (the walk stops there: a finer one is needed).
  enum class Status { kOk, kNotConverged, kBranchJump, kUnstable, kInadmissible, kStepTooLong };
  Status status = Status::kNotConverged;
  int failed_step = -1;                 // first step that failed, or -1.
  std::vector<Eigen::VectorXd> states;  // states[0] = start, states[steps] = end (on success).
  double max_step_displacement = 0.0;   // largest surface-sample move between two steps (m).
};

struct ContinuationOptions {
  int steps = 10;
  // A step whose converged state lies farther than this factor times the extrapolation's predicted
  // displacement (or than `max_jump` absolutely) from the prediction is a jump to another branch.
  double jump_factor = 4.0;
  double max_jump = 0.0;  // m, 0 = derived from the model's size.
  // m: stop with kStepTooLong at the first step that moves a surface sample farther; 0 = no limit.
  double max_step_move = 0.0;
};

// Walks m0 -> m1 in `steps` equal steps, each minimised from the Fig. 4 extrapolation (linear from
// two states, quadratic from three), refusing a step that jumps branch, loses stability or leaves
// the elastic limits. x0 must be a converged equilibrium at m0.
ContinuationResult FollowConstraintPath(EquilibriumSolver& solver, const Eigen::VectorXd& m0,
                                        const Eigen::VectorXd& x0, const Eigen::VectorXd& m1,
                                        const ContinuationOptions& options = {});

}  // namespace deformd::planner
