// A discrete elastic rod (Bergou et al., Discrete Elastic Rods, 2008, in its Cosserat form): N
// straight edges with a material frame each, stretching and shear per edge, bending and twist
// between adjacent frames, both ends clamped; m is the second end's pose relative to the first.
#pragma once

#include <string>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"
#include "deformd/planner/mechanics/object_spec.h"

namespace deformd::planner {

// State x = (x_0, ..., x_N, q_0, ..., q_{N+1}): node positions (m) and quaternions (w, x, y, z)
// of the frames; q_0 and q_{N+1} are the clamps at the ends, q_{e+1} the material frame of edge
// e (its first axis the tangent). The frames' rotations are R(q/|q|); a term ½k_g(|q|²-1)² fixes
// the scale of q, which no physical energy sees. m = (ξ1, ξ2, ξ3, rx, ry, rz): the position of
// x_N and the rotation vector of q_{N+1}; x_0 = 0 and q_0 = 1 (the rod lies along x1 at rest).
// Energy, with Ω = vee(skew(R_jᵀR_{j+1}))/ℓ_j (ℓ_j = l0, and l0/2 at the clamps) and
// Γ = R_eᵀ(x_{e+1} - x_e)/l0 - (1,0,0):
//   Σ_e ½ l0 (EA Γ1² + GA (Γ2² + Γ3²)) + Σ_j ½ ℓ_j (GJ Ω1² + EI (Ω2² + Ω3²)).
class ElasticRod final : public ElasticModel {
 public:
  // @throws std::invalid_argument naming the field when `spec` is not a valid elastic_rod.
  explicit ElasticRod(const ObjectSpec& spec);

  std::string_view type() const override { return "elastic_rod"; }
  const std::vector<ConstraintParameter>& constraint_parameters() const override {
    return spec_.constraints;
  }
  int num_coordinates() const override { return 3 * (edges_ + 1) + 4 * (edges_ + 2); }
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

  Eigen::VectorXd RestState() const;
  int node_offset(int i) const { return 3 * i; }
  int frame_offset(int j) const { return 3 * (edges_ + 1) + 4 * j; }
  double bending_stiffness() const { return EI_; }    // E·π r⁴/4 (N·m²).
  double torsional_stiffness() const { return GJ_; }  // G·π r⁴/2, G = E/(2(1+ν)) (N·m²).
  const ObjectSpec& spec() const { return spec_; }

 private:
  // Where Evaluate puts Hessian entries: as triplets (to find the pattern) or, the k-th entry,
  // added to values[slots[k]].
  struct HessianSink {
    std::vector<Eigen::Triplet<double>>* triplets = nullptr;
    double* values = nullptr;
    const int* slots = nullptr;
    void Add(int row, int col, double value) {
      if (triplets != nullptr) {
        triplets->emplace_back(row, col, value);
      } else {
        values[*slots++] += value;
      }
    }
  };
  // Energy; adds the gradient to *gradient and emits the Hessian into *hessian when non-null.
  double Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient, HessianSink* hessian) const;

  ObjectSpec spec_;
  ElasticLimits limits_;
  int edges_ = 0;
  double rest_length_ = 0.0;  // l0.
  double EA_ = 0.0, GA_ = 0.0, EI_ = 0.0, GJ_ = 0.0, gauge_ = 0.0;
  std::vector<int> fixed_;
  Eigen::SparseMatrix<double> pattern_;  // the Hessian's pattern, values zero.
  std::vector<int> slots_;               // value slot of each entry Evaluate emits, in order.
};

}  // namespace deformd::planner
