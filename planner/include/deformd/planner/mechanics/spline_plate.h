// The thin plate of paper §5.2: the profile as a piecewise cubic Hermite ("pseudo cubic") spline
// of n segments with control points P_i and vectors V_i, energy Eq. 3 by Gauss-Legendre quadrature
// per segment, both edges held in position and tangent direction: m = (ξ1, ξ3, θ).
#pragma once

#include <string>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/mechanics/plate_profile.h"

namespace deformd::planner {

// State x = (P_0, V_0, P_1, V_1, ..., P_{n-1}, V_{n-1}, P_n, b, θ), points and vectors in the x1-x3
// plane (m; vectors are dS/du), 4n+4 entries. V_n = b·(cos θ, sin θ). The constraint fixes P_0 =
// (0, 0), the x3 entry of V_0 = (a, 0) (start tangent along x1, a free), P_n = (ξ1, ξ3) and θ;
// a and b stay free (§5.2). Immutable.
class SplinePlate final : public ElasticModel {
 public:
  // @throws std::invalid_argument naming the field when `spec` is not a valid spline_plate.
  explicit SplinePlate(const ObjectSpec& spec);

  std::string_view type() const override { return "spline_plate"; }
  const std::vector<ConstraintParameter>& constraint_parameters() const override {
    return spec_.constraints;
  }
  int num_coordinates() const override { return 4 * spec_.segments + 4; }
  const std::vector<int>& fixed_indices() const override { return fixed_; }
  void ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const override;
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

  // The flat rest state, m = (L, 0, 0).
  Eigen::VectorXd RestState() const;
  // S(u) (m) in the x1-x3 plane. @pre 0 <= u <= 1.
  Eigen::Vector2d ProfilePoint(const Eigen::VectorXd& x, double u) const;
  const ObjectSpec& spec() const { return spec_; }

 private:
  // The curve coefficients (P_i, V_i) of x: V_n = b·(cos θ, sin θ).
  Eigen::VectorXd Coefficients(const Eigen::VectorXd& x) const;

  ObjectSpec spec_;
  internal::PlateSection plate_;
  ElasticLimits limits_;
  internal::ProfileQuadrature quad_;
  std::vector<int> fixed_;
  Eigen::Matrix<bool, -1, -1> pattern_;
};

}  // namespace deformd::planner
