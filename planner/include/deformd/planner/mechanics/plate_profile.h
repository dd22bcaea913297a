// Eq. 3 of the paper for a profile curve that is linear in its 2-D control entries: the energy of a
// thin plate bent along its length, its analytic gradient and Hessian, and the strains of
// Definition 4. Shared by bezier_plate (§5.1) and spline_plate (§5.2).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <functional>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/elastic_model.h"

namespace deformd::planner::internal {

// Plate constants of Eq. 3 (SI units).
struct PlateSection {
  double length = 0.0;          // L (m), rest length of the profile.
  double width = 0.0;           // W (m).
  double thickness = 0.0;       // h (m).
  double youngs_modulus = 0.0;  // E (Pa).
  double poisson_ratio = 0.0;   // ν.
  // E·W·L / (2(1-ν²)), the factor in front of the integral of Eq. 3 (J).
  double EnergyFactor() const {
    return youngs_modulus * width * length / (2.0 * (1.0 - poisson_ratio * poisson_ratio));
  }
  // Bending stiffness B = E·W·h³ / (12(1-ν²)) (N·m²).
  double BendingStiffness() const {
    return youngs_modulus * width * thickness * thickness * thickness /
           (12.0 * (1.0 - poisson_ratio * poisson_ratio));
  }
};

// Quadrature of Eq. 3 over u ∈ [0,1] for a curve S(u) = Σ_p φ_p(u) Q_p with 2-D control entries Q_p
// stored at y[2p], y[2p+1]. Point s uses K = `entries_per_point` consecutive entries p = first[s]
// + k, k < K, with basis derivative values d1[s*K+k] = φ'_p(u_s) and d2[s*K+k] = φ''_p(u_s).
struct ProfileQuadrature {
  int num_entries = 0;  // number of 2-D control entries Q_p.
  int entries_per_point = 0;
  std::vector<double> weight;  // du weight of each point for the bending term h³/12 χ².
  // du weight of each point for the stretching term h e²; empty = `weight`. A lower-order rule
  // here is selective reduced integration, which keeps a low-order curve from membrane locking.
  std::vector<double> stretch_weight;
  std::vector<int> first;
  std::vector<double> d1;
  std::vector<double> d2;
  int num_points() const { return static_cast<int>(weight.size()); }
};

// Stretching e and curvature χ of Eq. 3 at one point, from S' = a and S'' = b (u-derivatives).
struct ProfileStrain {
  double stretch = 0.0;    // e = (‖S'‖² - L²) / (2L²).
  double curvature = 0.0;  // χ = det(S', S'') / ‖S'‖³ (1/m).
};
ProfileStrain StrainAt(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double length);

// Energy of Eq. 3; adds its gradient (size 2·num_entries) to *gradient when non-null.
double ProfileEnergy(const ProfileQuadrature& quad, const PlateSection& plate,
                     const Eigen::VectorXd& y, Eigen::VectorXd* gradient);

// Adds the Hessian of Eq. 3 with respect to y to the dense symmetric *hessian, and its gradient
// to *gradient when non-null (the same values ProfileEnergy adds).
void AddProfileHessian(const ProfileQuadrature& quad, const PlateSection& plate,
                       const Eigen::VectorXd& y, Eigen::MatrixXd* hessian,
                       Eigen::VectorXd* gradient = nullptr);

// Multiplies each 2-D control entry Q_p, p in `entries`, by its own factor, chosen by a few
// Gauss-Newton steps to make the stretch e least at the stretching points (weighted least
// squares): directions are kept, so constraints on them still hold. For an initial guess whose
// geometry is right but whose parametrisation is not, which the stiff h·e² term punishes.
void ScaleEntriesAgainstStretch(const ProfileQuadrature& quad, double length,
                                const std::vector<int>& entries, Eigen::VectorXd* y);

// Moves the 2-D control entries `entries` of y by a few Gauss-Newton steps that make the stretch
// e least at the stretching points (weighted least squares, each step the smallest such move):
// the nearest curve to y that the stiff h·e² term does not punish, for an initial guess.
void ReduceStretch(const ProfileQuadrature& quad, double length, const std::vector<int>& entries,
                   Eigen::VectorXd* y);

// Largest |e| over the stretching points and |χ| over the bending points of the quadrature.
ProfileStrain LargestStrains(const ProfileQuadrature& quad, const PlateSection& plate,
                             const Eigen::VectorXd& y);

}  // namespace deformd::planner::internal

namespace deformd::planner::internal {

// The plate surface of a profile S(u) (points in the x1-x3 plane) sampled at `along` values of u
// evenly over [0, 1] and extruded along x2 over [-W/2, W/2] with `across` rows. Samples and mesh
// vertices are the same grid, row-major in u.
Shape BuildPlateShape(const std::function<Eigen::Vector2d(double)>& profile, int along,
                      double width, int across);

// The Definition 4 report of a plate: largest |e| and |χ| at the quadrature points against limits.
StrainReport PlateStrainReport(const ProfileQuadrature& quad, const PlateSection& plate,
                               const Eigen::VectorXd& y, double max_stretch, double max_curvature);

// Copies the entries of the dense symmetric `dense` that `mask` marks into *sparse. Reuses the
// sparse pattern (no allocation) when *sparse already has it.
void AssignMasked(const Eigen::MatrixXd& dense, const Eigen::Matrix<bool, -1, -1>& mask,
                  Eigen::SparseMatrix<double>* sparse);

}  // namespace deformd::planner::internal
