#include "deformd/planner/mechanics/spline_plate.h"

#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/bent_curve.h"

namespace deformd::planner {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kStretchPoints = 2;

// Gauss-Legendre nodes and weights on [0, 1], by Newton's method on the Legendre polynomial.
void GaussLegendre(int count, std::vector<double>* nodes, std::vector<double>* weights) {
  nodes->clear();
  weights->clear();
  for (int i = 1; i <= count; ++i) {
    double t = std::cos(kPi * (i - 0.25) / (count + 0.5));
    double derivative = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0, p1 = t;
      for (int k = 2; k <= count; ++k) {
        const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (count == 1) p0 = 1.0, p1 = t;
      derivative = count * (t * p1 - p0) / (t * t - 1.0);
      const double step = p1 / derivative;
      t -= step;
      if (std::abs(step) < 1e-16) break;
    }
    nodes->push_back(0.5 * (1.0 - t));
    weights->push_back(1.0 / ((1.0 - t * t) * derivative * derivative));  // 2/(...)·½.
  }
}

// Cubic Hermite basis h00, h10, h01, h11 and their first and second derivatives at t.
void Hermite(double t, double* h, double* d1, double* d2) {
  h[0] = 2 * t * t * t - 3 * t * t + 1;
  h[1] = t * t * t - 2 * t * t + t;
  h[2] = -2 * t * t * t + 3 * t * t;
  h[3] = t * t * t - t * t;
  d1[0] = 6 * t * t - 6 * t;
  d1[1] = 3 * t * t - 4 * t + 1;
  d1[2] = -6 * t * t + 6 * t;
  d1[3] = 3 * t * t - 2 * t;
  d2[0] = 12 * t - 6;
  d2[1] = 6 * t - 4;
  d2[2] = -12 * t + 6;
  d2[3] = 6 * t - 2;
}

}  // namespace

SplinePlate::SplinePlate(const ObjectSpec& spec) : spec_(spec) {
  DEFORMD_REQUIRE(
      spec.type == ModelType::kSplinePlate,
      "type must be spline_plate for a SplinePlate, got " + std::string(ModelTypeName(spec.type)));
  ValidateObjectSpec(spec_);
  plate_ = {spec_.length, spec_.width, spec_.thickness, spec_.youngs_modulus, spec_.poisson_ratio};
  limits_ = DeriveElasticLimits(spec_);
  const int n = spec_.segments;
  // Bending by `gauss_points` Gauss-Legendre points per segment, stretching by the 2-point rule
  // at its own points (selective reduced integration): a cubic cannot keep |S'| = L exactly, and
  // integrating h·e² exactly would lock the thin plate against bending (membrane locking).
  std::vector<double> nodes, weights, stretch_nodes, stretch_weights;
  GaussLegendre(spec_.gauss_points, &nodes, &weights);
  GaussLegendre(kStretchPoints, &stretch_nodes, &stretch_weights);
  quad_.num_entries = 2 * (n + 1);
  quad_.entries_per_point = 4;
  double h[4], d1[4], d2[4];
  auto add_point = [&](int i, double t, double bend_weight, double stretch_weight) {
    Hermite(t, h, d1, d2);
    quad_.weight.push_back(bend_weight / n);
    quad_.stretch_weight.push_back(stretch_weight / n);
    // Entries P_i, V_i, P_{i+1}, V_{i+1}; S(u) = h00 P_i + h10 V_i/n + h01 P_{i+1} + h11 V_{i+1}/n
    // with u = (i + t)/n, so d/du = n·d/dt.
    const double scale1[4] = {double(n), 1.0, double(n), 1.0};
    const double scale2[4] = {double(n) * n, double(n), double(n) * n, double(n)};
    quad_.first.push_back(2 * i);
    for (int k = 0; k < 4; ++k) {
      quad_.d1.push_back(scale1[k] * d1[k]);
      quad_.d2.push_back(scale2[k] * d2[k]);
    }
  };
  for (int i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < nodes.size(); ++j) add_point(i, nodes[j], weights[j], 0.0);
    for (std::size_t j = 0; j < stretch_nodes.size(); ++j) {
      add_point(i, stretch_nodes[j], 0.0, stretch_weights[j]);
    }
  }
  fixed_ = {0, 1, 3, 4 * n, 4 * n + 1, 4 * n + 3};
  const int size = num_coordinates();
  pattern_.resize(size, size);
  for (int r = 0; r < size; ++r) {
    for (int c = 0; c < size; ++c) pattern_(r, c) = std::abs(r / 4 - c / 4) <= 1;
  }
}

void SplinePlate::ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const {
  const int n = spec_.segments;
  (*x)[0] = 0.0;
  (*x)[1] = 0.0;
  (*x)[3] = 0.0;
  (*x)[4 * n] = m[0];
  (*x)[4 * n + 1] = m[1];
  (*x)[4 * n + 3] = m[2];
}

Eigen::VectorXd SplinePlate::RestState() const {
  const int n = spec_.segments;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(num_coordinates());
  for (int i = 0; i <= n; ++i) {
    x[4 * i] = spec_.length * i / n;
    x[4 * i + 2] = spec_.length;  // V_i = (L, 0); for i = n this is b = L.
  }
  return x;
}

Eigen::VectorXd SplinePlate::InitialGuess(const Eigen::VectorXd& m) const {
  // Knots at equal arc length on a curve of length L from (0,0) along x1 to (ξ1, ξ3) along θ,
  // bulged like the first clamped mode; V_i = L·(unit tangent), i.e. dS/du of a unit-speed curve.
  const int n = spec_.segments;
  const double L = spec_.length;
  const Eigen::Vector3d end_tangent(std::cos(m[2]), 0.0, std::sin(m[2]));
  // With both edges level and parallel (ξ3 = θ = 0) that curve is the clamped elastica itself.
  const bool level = m[1] == 0.0 && m[2] == 0.0 && m[0] > 0.0 && m[0] < L;
  const internal::BentCurve curve =
      level ? internal::MakeElastica(m[0], L, /*clamped=*/true, n + 1)
            : internal::MakeBentCurve(Eigen::Vector3d(m[0], 0.0, m[1]), Eigen::Vector3d::UnitX(),
                                      end_tangent, Eigen::Vector3d::UnitZ(), L, n + 1);
  Eigen::VectorXd x(num_coordinates());
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector3d& p = curve.points[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& t = curve.tangents[static_cast<std::size_t>(i)];
    x.segment<2>(4 * i) = Eigen::Vector2d(p.x(), p.z());
    if (i < n) x.segment<2>(4 * i + 2) = L * Eigen::Vector2d(t.x(), t.z());
  }
  x[4 * n + 2] = L;
  ApplyConstraint(m, &x);
  // Knot vectors of length L give a Hermite segment that turns much a speed below L between its
  // knots (about 6 % for the clamped elastica on 4 segments): lengthen them until the stretch
  // at the stretching points is least. The minimisation then starts near its energy instead
  // of 100 times above it.
  Eigen::VectorXd y = Coefficients(x);
  std::vector<int> vectors;
  for (int i = 0; i <= n; ++i) vectors.push_back(2 * i + 1);
  internal::ScaleEntriesAgainstStretch(quad_, L, vectors, &y);
  x.segment(2, 4 * n - 2) = y.segment(2, 4 * n - 2);  // all but P_0 and the last knot.
  x[4 * n + 2] = y.segment<2>(4 * n + 2).norm();
  // Then the interior knots move to the nearest curve of least stretch.
  PrepareStart(&x);
  return x;
}

void SplinePlate::PrepareStart(Eigen::VectorXd* x) const {
  // The interior knots P_1, V_1 ... P_{n-1}, V_{n-1} (coordinates 4 to 4n-1 of x and y alike).
  const int n = spec_.segments;
  Eigen::VectorXd y = Coefficients(*x);
  std::vector<int> inner;
  for (int p = 2; p < 2 * n; ++p) inner.push_back(p);
  internal::ReduceStretch(quad_, spec_.length, inner, &y);
  x->segment(4, 4 * (n - 1)) = y.segment(4, 4 * (n - 1));
}

Eigen::VectorXd SplinePlate::BranchInitialGuess(const Eigen::VectorXd& m, int branch) const {
  Eigen::VectorXd x = InitialGuess(m);
  if (branch == 1) {
    // (p_x, p_z, v_x, v_z) per knot: negate the x3 parts of the free knots, then the constraint
    // puts the held edges (position, tangent) back where m says.
    for (Eigen::Index i = 1; i < 4 * spec_.segments; i += 2) x[i] = -x[i];
    ApplyConstraint(m, &x);
  }
  return x;
}

Eigen::VectorXd SplinePlate::Coefficients(const Eigen::VectorXd& x) const {
  const int n = spec_.segments;
  Eigen::VectorXd y = x;
  const double b = x[4 * n + 2], theta = x[4 * n + 3];
  y[4 * n + 2] = b * std::cos(theta);
  y[4 * n + 3] = b * std::sin(theta);
  return y;
}

double SplinePlate::Energy(const Eigen::VectorXd& x) const {
  return internal::ProfileEnergy(quad_, plate_, Coefficients(x), nullptr);
}

double SplinePlate::EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  const int n = spec_.segments;
  gradient->setZero(x.size());
  const double energy = internal::ProfileEnergy(quad_, plate_, Coefficients(x), gradient);
  // Chain rule through V_n = b·(cos θ, sin θ).
  const double b = x[4 * n + 2], c = std::cos(x[4 * n + 3]), s = std::sin(x[4 * n + 3]);
  const double g1 = (*gradient)[4 * n + 2], g3 = (*gradient)[4 * n + 3];
  (*gradient)[4 * n + 2] = g1 * c + g3 * s;
  (*gradient)[4 * n + 3] = b * (-g1 * s + g3 * c);
  return energy;
}

void SplinePlate::Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const {
  const int n = spec_.segments;
  const int size = num_coordinates();
  const Eigen::VectorXd y = Coefficients(x);
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(size, size);
  Eigen::VectorXd gy = Eigen::VectorXd::Zero(size);
  internal::AddProfileHessian(quad_, plate_, y, &h, &gy);
  const double b = x[4 * n + 2], c = std::cos(x[4 * n + 3]), s = std::sin(x[4 * n + 3]);
  const int ib = 4 * n + 2, it = 4 * n + 3;
  // H_x = Jᵀ H_y J + Σ_k ∂E/∂y_k ∇²y_k, J the identity but for the columns of b and θ
  // (∂y/∂b = (c, s), ∂y/∂θ = b·(-s, c)): H_y J changes those two columns, Jᵀ(H_y J) those rows.
  for (int r = 0; r < size; ++r) {
    const double hb = h(r, ib), ht = h(r, it);
    h(r, ib) = c * hb + s * ht;
    h(r, it) = -b * s * hb + b * c * ht;
  }
  for (int col = 0; col < size; ++col) {
    const double hb = h(ib, col), ht = h(it, col);
    h(ib, col) = c * hb + s * ht;
    h(it, col) = -b * s * hb + b * c * ht;
  }
  const double g1 = gy[ib], g3 = gy[it];
  h(ib, it) += -g1 * s + g3 * c;
  h(it, ib) += -g1 * s + g3 * c;
  h(it, it) += -b * (g1 * c + g3 * s);
  internal::AssignMasked(h, pattern_, hessian);
}

StrainReport SplinePlate::Strains(const Eigen::VectorXd& x) const {
  return internal::PlateStrainReport(quad_, plate_, Coefficients(x), limits_.max_stretch,
                                     limits_.max_curvature);
}

Eigen::Vector2d SplinePlate::ProfilePoint(const Eigen::VectorXd& x, double u) const {
  const int n = spec_.segments;
  const Eigen::VectorXd y = Coefficients(x);
  const int i = std::min(n - 1, static_cast<int>(std::floor(u * n)));
  const double t = u * n - i;
  double h[4], d1[4], d2[4];
  Hermite(t, h, d1, d2);
  return h[0] * y.segment<2>(4 * i) + h[1] * y.segment<2>(4 * i + 2) / n +
         h[2] * y.segment<2>(4 * i + 4) + h[3] * y.segment<2>(4 * i + 6) / n;
}

Shape SplinePlate::ComputeShape(const Eigen::VectorXd& x) const {
  return internal::BuildPlateShape([this, &x](double u) { return ProfilePoint(x, u); },
                                   spec_.samples_along, spec_.width, spec_.samples_across);
}

GraspFrames SplinePlate::ComputeGraspFrames(const Eigen::VectorXd& m) const {
  // A2 at (ξ1, 0, ξ3), its x axis along the held tangent (cos θ, 0, sin θ): rotation about x2 by
  // -θ.
  GraspFrames frames;
  frames.X_OA2.translation() = Eigen::Vector3d(m[0], 0.0, m[1]);
  frames.X_OA2.linear() = Eigen::AngleAxisd(-m[2], Eigen::Vector3d::UnitY()).toRotationMatrix();
  return frames;
}

double SplinePlate::force_scale() const {
  return plate_.BendingStiffness() / (spec_.length * spec_.length);
}

}  // namespace deformd::planner
