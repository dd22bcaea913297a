// The elastic pipe of paper §5.3: an n1×n2×n3 lattice of mass points joined by linear springs
// ½k_lin(l - l0)² to their 6 neighbours and by 3 angular springs ½k_ang cos²θ per point, one end
// face fixed and the other placed by m = (ξ1, ξ2, ξ3, θ, φ) without twist.
#pragma once

#include <string>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::planner {

// State x = the positions (m) of all points, point (i, j, k) at 3·((i·n2 + j)·n3 + k), i along x1.
// At rest, point (i, j, k) is at (i·L1/(n1-1), (j/(n2-1) - ½)·L2, (k/(n3-1) - ½)·L3). The face
// i = 0 stays at rest; the face i = n1-1 is moved rigidly to X_OA2(m). Immutable.
class SpringPipe final : public ElasticModel {
 public:
  // @throws std::invalid_argument naming the field when `spec` is not a valid spring_pipe.
  explicit SpringPipe(const ObjectSpec& spec);

  std::string_view type() const override { return "spring_pipe"; }
  const std::vector<ConstraintParameter>& constraint_parameters() const override {
    return spec_.constraints;
  }
  int num_coordinates() const override { return 3 * num_points_; }
  const std::vector<int>& fixed_indices() const override { return fixed_; }
  void ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const override;
  Eigen::VectorXd InitialGuess(const Eigen::VectorXd& m) const override;
  double Energy(const Eigen::VectorXd& x) const override;
  double EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const override;
  void Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const override;
  StrainReport Strains(const Eigen::VectorXd& x) const override;
  Shape ComputeShape(const Eigen::VectorXd& x) const override;
  GraspFrames ComputeGraspFrames(const Eigen::VectorXd& m) const override;
  std::string ParameterText() const override { return ObjectSpecText(spec_); }
  double force_scale() const override;
  double length_scale() const override { return spec_.length; }

  // §5.3: k_lin = (n1-1)/(n2·n3) · L2·L3/L1 · E(1-ν)/((1+ν)(1-2ν)) (N/m), calibrated on a uniform
  // stretch along x1 without lateral strain; k_ang = L1·L2·L3 / (2(n1-1)(n2-1)) · E/(1+ν) (J).
  double linear_stiffness() const { return k_lin_; }
  double angular_stiffness() const { return k_ang_; }
  Eigen::VectorXd RestState() const { return rest_; }
  int PointIndex(int i, int j, int k) const {
    return (i * spec_.lattice_n2 + j) * spec_.lattice_n3 + k;
  }
  const ObjectSpec& spec() const { return spec_; }

 private:
  struct LinearSpring {
    int a, b;
    double rest_length;
  };
  struct AngularSpring {
    int center, a, b;  // the angle between edges center→a and center→b.
  };
  double Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const;

  ObjectSpec spec_;
  ElasticLimits limits_;
  int num_points_ = 0;
  double k_lin_ = 0.0;
  double k_ang_ = 0.0;
  Eigen::VectorXd rest_;
  std::vector<LinearSpring> linear_;
  std::vector<AngularSpring> angular_;
  std::vector<int> fixed_;
  Eigen::SparseMatrix<double> pattern_;  // the Hessian's pattern, values zero.
  // Per spring, the value slot of `pattern_` where each column of each 3×3 block starts (its
  // rows follow): 12 per linear spring, 27 per angular spring.
  std::vector<int> linear_slots_;
  std::vector<int> angular_slots_;
};

}  // namespace deformd::planner
