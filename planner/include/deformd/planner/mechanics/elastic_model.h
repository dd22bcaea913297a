// The one interface every elastic object model implements (DESIGN.md §3, paper §2 and §5).
// A state x holds every coordinate of the discretisation; an actuator constraint m fixes some of
// them (the same indices for every m), and an equilibrium minimises the energy over the rest.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string>
#include <string_view>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

// One coordinate of the actuator constraint m, with the range the object file allows.
struct ConstraintParameter {
  std::string name;  // e.g. "d", "xi1", "theta".
  std::string unit;  // "m" or "rad".
  double min = 0.0;
  double max = 0.0;
};

// Largest local strains of a state against the material's elastic limits (Definition 4).
struct StrainReport {
  double max_stretch = 0.0;    // largest |e| (dimensionless) over all samples / springs / segments.
  double max_curvature = 0.0;  // largest |χ| (1/m); for lattices the largest angular strain.
  double stretch_limit = 0.0;  // e_max.
  double curvature_limit = 0.0;  // χ_max.
  bool admissible() const { return max_stretch < stretch_limit && max_curvature < curvature_limit; }
};

// Actuator grasp frames in the object frame O: X_OA1 is fixed, X_OA2 follows the constraint m.
struct GraspFrames {
  Pose X_OA1 = Pose::Identity();
  Pose X_OA2 = Pose::Identity();
};

// An elastic object discretised into a finite state vector. Implementations are immutable after
// construction and safe to share between threads; per-call scratch lives in the caller.
class ElasticModel {
 public:
  virtual ~ElasticModel() = default;

  // "bezier_plate", "spline_plate", "spring_pipe" or "elastic_rod".
  virtual std::string_view type() const = 0;

  // The coordinates of m, in order.
  virtual const std::vector<ConstraintParameter>& constraint_parameters() const = 0;
  int num_constraints() const { return static_cast<int>(constraint_parameters().size()); }

  // Size of a state x.
  virtual int num_coordinates() const = 0;

  // Indices of x that the constraint fixes (sorted, the same for every m). The others are free.
  virtual const std::vector<int>& fixed_indices() const = 0;

  // Writes the values that m imposes into the fixed entries of *x; leaves the free entries as they
  // are. @pre m.size() == num_constraints(), x->size() == num_coordinates().
  virtual void ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const = 0;

  // A state that satisfies m, from which a minimisation converges to the natural branch.
  virtual Eigen::VectorXd InitialGuess(const Eigen::VectorXd& m) const = 0;

  // How many initial guesses lead to distinct equilibrium branches at one m: 2 for a plate, whose
  // held edges pushed together buckle it up or down (§5.1), 1 for models without such a symmetry.
  // The library minimises from every one of them.
  virtual int num_branches() const { return 1; }

  // The initial guess leaning towards `branch`: branch 0 is InitialGuess(m), the others are the
  // model's own (a plate's is its mirror image through x3 = 0). It satisfies m.
  // @pre 0 <= branch < num_branches(), m.size() == num_constraints().
  virtual Eigen::VectorXd BranchInitialGuess(const Eigen::VectorXd& m, int /*branch*/) const {
    return InitialGuess(m);
  }

  // Cheaply improves a predicted start state before a minimisation, leaving the fixed entries as
  // they are: a plate moves its free control entries to the nearest curve of least stretch, which
  // an extrapolated or fitted curve lacks and its stiff stretching term punishes. Never applied
  // to a converged state. Default: leaves *x as it is. @pre x->size() == num_coordinates().
  virtual void PrepareStart(Eigen::VectorXd* /*x*/) const {}

  // Elastic energy (J) and its analytic derivatives with respect to all of x.
  virtual double Energy(const Eigen::VectorXd& x) const = 0;
  virtual double EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const = 0;
  // Full symmetric Hessian (both triangles stored), num_coordinates() square.
  virtual void Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const = 0;

  // Largest local strains of x against the elastic limits (Definition 4).
  virtual StrainReport Strains(const Eigen::VectorXd& x) const = 0;

  // Surface samples, triangle mesh and bounds of state x in frame O.
  virtual Shape ComputeShape(const Eigen::VectorXd& x) const = 0;

  // Grasp frames for constraint m.
  virtual GraspFrames ComputeGraspFrames(const Eigen::VectorXd& m) const = 0;

  // A characteristic generalised force (N, or N·m for angular coordinates) of this object, e.g. its
  // bending stiffness over its length squared. The solver's gradient tolerance is relative to it.
  virtual double force_scale() const { return 1.0; }

  // A characteristic length (m) of the object, e.g. its rest length. Continuation derives its
  // branch-jump threshold from it.
  virtual double length_scale() const { return 1.0; }

  // A canonical text of every parameter that changes any result of this model (geometry,
  // material, discretisation, limits, ranges). Libraries store it and its hash.
  virtual std::string ParameterText() const = 0;
};

}  // namespace deformd::planner
