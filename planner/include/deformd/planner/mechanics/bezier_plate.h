// The thin plate of paper §5.1: a profile S(u) in the x1-x3 plane as a Bézier curve, extruded along
// its width W (x2), energy Eq. 3 by Simpson's rule, bent by pushing its held edges to a distance d.
#pragma once

#include <string>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/mechanics/plate_profile.h"

namespace deformd::planner {

// State x = (P_0, ..., P_n), P_p = (x1, x3) of control point p (m), 2(n+1) entries. The constraint
// m = (d) fixes P_0 = (0, 0) and P_n = (d, 0) (§5.1); the held edges are pinned (free tangents).
// Immutable; copy/move as a value.
class BezierPlate final : public ElasticModel {
 public:
  // @throws std::invalid_argument naming the field when `spec` is not a valid bezier_plate.
  explicit BezierPlate(const ObjectSpec& spec);

  std::string_view type() const override { return "bezier_plate"; }
  const std::vector<ConstraintParameter>& constraint_parameters() const override {
    return spec_.constraints;
  }
  int num_coordinates() const override { return 2 * (spec_.control_points); }
  const std::vector<int>& fixed_indices() const override { return fixed_; }
  void ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const override;
  // Within the table's span (see start_table_nodes), the cubic Hermite interpolation of the
  // table's equilibria; elsewhere the least-squares fit of the pinned Euler elastica.
  Eigen::VectorXd InitialGuess(const Eigen::VectorXd& m) const override;
  // Two branches: bulging towards +x3 (InitialGuess) and its mirror image towards -x3.
  int num_branches() const override { return 2; }
  Eigen::VectorXd BranchInitialGuess(const Eigen::VectorXd& m, int branch) const override;
  // Moves the free control entries to the nearest curve of least stretch (ReduceStretch).
  void PrepareStart(Eigen::VectorXd* x) const override;
  double Energy(const Eigen::VectorXd& x) const override;
  double EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const override;
  void Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const override;
  StrainReport Strains(const Eigen::VectorXd& x) const override;
  Shape ComputeShape(const Eigen::VectorXd& x) const override;
  GraspFrames ComputeGraspFrames(const Eigen::VectorXd& m) const override;
  std::string ParameterText() const override { return ObjectSpecText(spec_); }
  double force_scale() const override;
  double length_scale() const override { return spec_.length; }

  // The rest state: control points evenly spaced on [0, L].
  Eigen::VectorXd RestState() const;
  // S(u) (m) in the x1-x3 plane. @pre 0 <= u <= 1.
  Eigen::Vector2d ProfilePoint(const Eigen::VectorXd& x, double u) const;
  const ObjectSpec& spec() const { return spec_; }

  // The start table: equilibria of the +x3 branch (minimised from the elastica fit, as any cold
  // start away from the table) and their derivatives along the constraint, at nodes evenly
  // spaced in u = sqrt(L - d) over the constraint range up to d = 0.99 L (u makes the buckled
  // shape smooth where d nears L). Built once by the constructor, which takes about
  // start_table_nodes() cold minimisations longer for it; 0 nodes when the range has no room for
  // a table or a node's minimisation did not end in a stable equilibrium.
  int start_table_nodes() const { return static_cast<int>(table_states_.size()); }

 private:
  // The elastica-fit start of §5.1 (see InitialGuess), with the stretch reduced.
  Eigen::VectorXd ElasticaGuess(const Eigen::VectorXd& m) const;
  void BuildStartTable();

  ObjectSpec spec_;
  internal::PlateSection plate_;
  ElasticLimits limits_;
  internal::ProfileQuadrature quad_;
  std::vector<int> fixed_;
  Eigen::Matrix<bool, -1, -1> pattern_;
  Eigen::MatrixXd fit_;       // interior control points = fit_ · (samples - P_n part).
  Eigen::VectorXd fit_last_;  // B_n^n at the fit samples (the P_n part).
  double table_u0_ = 0.0, table_du_ = 0.0;     // first node and spacing in u = sqrt(L - d) (√m).
  std::vector<Eigen::VectorXd> table_states_;  // equilibria at the nodes.
  std::vector<Eigen::VectorXd> table_slopes_;  // their derivatives dx/du.
};

}  // namespace deformd::planner
