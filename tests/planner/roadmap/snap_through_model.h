// A one-coordinate elastic model for tests whose straight state becomes unstable under the
// constraint: E(q; m) = (m - m_c)/2 · q² + q⁴/4. For m > m_c, q = 0 is the stable minimum; for
// m < m_c, q = 0 stays an equilibrium (zero gradient) but a maximum along q: unstable (Definition
// 3).
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner::testing {

class SnapThroughModel : public ElasticModel {
 public:
  static constexpr double kCritical = 0.5;

  std::string_view type() const override { return "snap_through"; }
  const std::vector<ConstraintParameter>& constraint_parameters() const override { return params_; }
  int num_coordinates() const override { return 2; }  // x = (m, q).
  const std::vector<int>& fixed_indices() const override { return fixed_; }
  void ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const override {
    (*x)[0] = m[0];
  }
  Eigen::VectorXd InitialGuess(const Eigen::VectorXd& m) const override {
    return Eigen::Vector2d(m[0], 0.0);  // straight.
  }
  double Energy(const Eigen::VectorXd& x) const override {
    const double a = x[0] - kCritical, q = x[1];
    return 0.5 * a * q * q + 0.25 * q * q * q * q;
  }
  double EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const override {
    const double a = x[0] - kCritical, q = x[1];
    gradient->resize(2);
    (*gradient)[0] = 0.5 * q * q;
    (*gradient)[1] = a * q + q * q * q;
    return Energy(x);
  }
  void Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const override {
    const double a = x[0] - kCritical, q = x[1];
    hessian->resize(2, 2);
    hessian->setZero();
    std::vector<Eigen::Triplet<double>> t{
        {0, 0, 0.0}, {0, 1, q}, {1, 0, q}, {1, 1, a + 3.0 * q * q}};
    hessian->setFromTriplets(t.begin(), t.end());
  }
  StrainReport Strains(const Eigen::VectorXd& x) const override {
    StrainReport r;
    r.max_stretch = 0.0;
    r.max_curvature = std::abs(x[1]);
    r.stretch_limit = 1.0;
    r.curvature_limit = 10.0;
    return r;
  }
  // A 0.1 m square in the x-y plane of O, its far edge lifted by q · 0.01 m.
  Shape ComputeShape(const Eigen::VectorXd& x) const override {
    Shape s;
    s.vertices = {{0, 0, 0}, {0.1, 0, 0.01 * x[1]}, {0.1, 0.1, 0.01 * x[1]}, {0, 0.1, 0}};
    s.triangles = {{0, 1, 2}, {0, 2, 3}};
    s.samples = s.vertices;
    s.UpdateBounds();
    return s;
  }
  GraspFrames ComputeGraspFrames(const Eigen::VectorXd&) const override { return {}; }
  std::string ParameterText() const override { return "snap_through m_c=0.5"; }

 private:
  std::vector<ConstraintParameter> params_{{"m", "m", 0.3, 1.0}};
  std::vector<int> fixed_{0};
};

}  // namespace deformd::planner::testing
