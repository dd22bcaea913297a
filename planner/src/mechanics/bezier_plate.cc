#include "deformd/planner/mechanics/bezier_plate.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/bent_curve.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"

namespace deformd::planner {
namespace {

double Binomial(int n, int k) {
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return b;
}

// Bernstein polynomial B_n^p(u); zero outside 0 <= p <= n.
double Bernstein(int n, int p, double u) {
  if (p < 0 || p > n) return 0.0;
  return Binomial(n, p) * std::pow(u, p) * std::pow(1.0 - u, n - p);
}

}  // namespace

BezierPlate::BezierPlate(const ObjectSpec& spec) : spec_(spec) {
  DEFORMD_REQUIRE(
      spec.type == ModelType::kBezierPlate,
      "type must be bezier_plate for a BezierPlate, got " + std::string(ModelTypeName(spec.type)));
  ValidateObjectSpec(spec_);
  plate_ = {spec_.length, spec_.width, spec_.thickness, spec_.youngs_modulus, spec_.poisson_ratio};
  limits_ = DeriveElasticLimits(spec_);
  const int n = spec_.control_points - 1;  // degree.
  const int samples = spec_.simpson_points;
  // Simpson's rule on [0,1] (§4.2): weights (1, 4, 2, ..., 4, 1)·Δu/3.
  quad_.num_entries = n + 1;
  quad_.entries_per_point = n + 1;
  const double du = 1.0 / (samples - 1);
  for (int s = 0; s < samples; ++s) {
    const double u = s * du;
    const double w = (s == 0 || s == samples - 1) ? 1.0 : (s % 2 == 1 ? 4.0 : 2.0);
    quad_.weight.push_back(w * du / 3.0);
    quad_.first.push_back(0);
    for (int p = 0; p <= n; ++p) {
      quad_.d1.push_back(n * (Bernstein(n - 1, p - 1, u) - Bernstein(n - 1, p, u)));
      quad_.d2.push_back(
          n * (n - 1) *
          (Bernstein(n - 2, p - 2, u) - 2.0 * Bernstein(n - 2, p - 1, u) + Bernstein(n - 2, p, u)));
    }
  }
  fixed_ = {0, 1, 2 * n, 2 * n + 1};
  // Least squares of the interior control points against 4n+1 curve samples at u_j = j/(4n).
  const int fit_samples = 4 * n + 1;
  Eigen::MatrixXd basis(fit_samples, std::max(n - 1, 0));
  fit_last_.resize(fit_samples);
  for (int j = 0; j < fit_samples; ++j) {
    const double u = static_cast<double>(j) / (fit_samples - 1);
    for (int p = 1; p < n; ++p) basis(j, p - 1) = Bernstein(n, p, u);
    fit_last_[j] = Bernstein(n, n, u);
  }
  fit_ = basis.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(fit_samples, fit_samples));
  pattern_ = Eigen::Matrix<bool, -1, -1>::Constant(2 * (n + 1), 2 * (n + 1), true);
  BuildStartTable();
}

void BezierPlate::BuildStartTable() {
  // Nodes evenly spaced in u = sqrt(L - d): the buckled shape grows like sqrt(L - d) near the
  // flat plate, so it is smooth in u, and a cubic in u between nodes lands Newton within its
  // tolerance in about one step. The table stops at d = 0.99 L, clear of the bifurcation just
  // below d = L (compression π²h²/(12L²) of the flat plate), where the elastica start is kept.
  constexpr int kNodes = 48;
  const double L = spec_.length;
  const ConstraintParameter& range = spec_.constraints.front();
  const double d_lo = range.min, d_hi = std::min(range.max, 0.99 * L);
  if (!(d_lo < d_hi) || !(d_lo > 0.0)) return;
  const double u_lo = std::sqrt(L - d_hi), u_hi = std::sqrt(L - d_lo);
  const double du = (u_hi - u_lo) / (kNodes - 1);
  const int n = spec_.control_points - 1;
  EquilibriumSolver solver(*this);  // table_states_ is empty: InitialGuess is the elastica's.
  std::vector<Eigen::VectorXd> states, slopes;
  Eigen::SparseMatrix<double> hessian;
  std::vector<int> free;
  for (int i = 0; i < num_coordinates(); ++i) {
    if (!std::binary_search(fixed_.begin(), fixed_.end(), i)) free.push_back(i);
  }
  const auto nf = static_cast<Eigen::Index>(free.size());
  for (int j = 0; j < kNodes; ++j) {
    const double u = u_lo + j * du;
    const Eigen::VectorXd m = Eigen::VectorXd::Constant(1, L - u * u);
    const EquilibriumResult result = solver.SolveCold(m);
    if (!result.converged() || !result.stable) return;  // no table: the elastica start everywhere.
    // Implicit function theorem on the free gradient g_f(x_f, d) = 0: H_ff·dx_f/dd = -∂g_f/∂d,
    // ∂g_f/∂d the Hessian column of d's coordinate (x1 of P_n); dd/du = -2u.
    Hessian(result.x, &hessian);
    const Eigen::MatrixXd dense(hessian);
    Eigen::MatrixXd hff(nf, nf);
    Eigen::VectorXd column(nf);
    for (Eigen::Index r = 0; r < nf; ++r) {
      column[r] = dense(free[static_cast<std::size_t>(r)], 2 * n);
      for (Eigen::Index c = 0; c < nf; ++c) {
        hff(r, c) = dense(free[static_cast<std::size_t>(r)], free[static_cast<std::size_t>(c)]);
      }
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(hff);
    if (llt.info() != Eigen::Success) return;
    const Eigen::VectorXd dxf = llt.solve(-column);
    Eigen::VectorXd slope = Eigen::VectorXd::Zero(num_coordinates());
    for (Eigen::Index r = 0; r < nf; ++r) {
      slope[free[static_cast<std::size_t>(r)]] = -2.0 * u * dxf[r];
    }
    slope[2 * n] = -2.0 * u;
    states.push_back(result.x);
    slopes.push_back(slope);
  }
  table_u0_ = u_lo;
  table_du_ = du;
  table_states_ = std::move(states);
  table_slopes_ = std::move(slopes);
}

void BezierPlate::ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const {
  const int n = spec_.control_points - 1;
  (*x)[0] = 0.0;
  (*x)[1] = 0.0;
  (*x)[2 * n] = m[0];
  (*x)[2 * n + 1] = 0.0;
}

Eigen::VectorXd BezierPlate::RestState() const {
  const int n = spec_.control_points - 1;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2 * (n + 1));
  for (int p = 0; p <= n; ++p) x[2 * p] = spec_.length * p / n;
  return x;
}

Eigen::VectorXd BezierPlate::InitialGuess(const Eigen::VectorXd& m) const {
  const int nodes = start_table_nodes();
  if (nodes > 1 && m[0] < spec_.length) {
    const double t = (std::sqrt(spec_.length - m[0]) - table_u0_) / table_du_;
    if (t >= 0.0 && t <= nodes - 1) {
      // Cubic Hermite between the two nodes around u, in the node interval's own unit.
      const int i = std::min(static_cast<int>(t), nodes - 2);
      const double s = t - i, s2 = s * s, s3 = s2 * s;
      const auto k = static_cast<std::size_t>(i);
      Eigen::VectorXd x = (2 * s3 - 3 * s2 + 1) * table_states_[k] +
                          ((s3 - 2 * s2 + s) * table_du_) * table_slopes_[k] +
                          (-2 * s3 + 3 * s2) * table_states_[k + 1] +
                          ((s3 - s2) * table_du_) * table_slopes_[k + 1];
      ApplyConstraint(m, &x);
      return x;
    }
  }
  return ElasticaGuess(m);
}

Eigen::VectorXd BezierPlate::ElasticaGuess(const Eigen::VectorXd& m) const {
  // The least-squares Bézier fit, at u = s/L, of the pinned Euler elastica over [0, d] bulging to
  // +x3 (the inextensible limit of the equilibrium): Newton lands on the upper branch in a few
  // steps.
  const int n = spec_.control_points - 1;
  const int samples = static_cast<int>(fit_.cols());
  const internal::BentCurve curve =
      m[0] > 0.0 && m[0] < spec_.length
          ? internal::MakeElastica(m[0], spec_.length, /*clamped=*/false, samples)
          : internal::MakeBentCurve(Eigen::Vector3d(m[0], 0.0, 0.0), Eigen::Vector3d::Zero(),
                                    Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), spec_.length,
                                    samples);
  Eigen::MatrixXd target(fit_.cols(), 2);
  for (Eigen::Index j = 0; j < fit_.cols(); ++j) {
    target(j, 0) = curve.points[static_cast<std::size_t>(j)].x() - fit_last_[j] * m[0];
    target(j, 1) = curve.points[static_cast<std::size_t>(j)].z();
  }
  const Eigen::MatrixXd interior = fit_ * target;
  Eigen::VectorXd x(2 * (n + 1));
  for (int p = 1; p < n; ++p) x.segment<2>(2 * p) = interior.row(p - 1).transpose();
  ApplyConstraint(m, &x);
  // The fit's parametrisation is only near arc length; the stiff stretching term sees that.
  PrepareStart(&x);
  return x;
}

void BezierPlate::PrepareStart(Eigen::VectorXd* x) const {
  const int n = spec_.control_points - 1;
  std::vector<int> interior_points;
  for (int p = 1; p < n; ++p) interior_points.push_back(p);
  internal::ReduceStretch(quad_, spec_.length, interior_points, x);
}

Eigen::VectorXd BezierPlate::BranchInitialGuess(const Eigen::VectorXd& m, int branch) const {
  Eigen::VectorXd x = InitialGuess(m);
  if (branch == 1) {
    // (x1, x3) per control point: negate every x3. The held edges lie in x3 = 0, so the mirror
    // satisfies the same constraint.
    for (Eigen::Index i = 1; i < x.size(); i += 2) x[i] = -x[i];
    ApplyConstraint(m, &x);
  }
  return x;
}

double BezierPlate::Energy(const Eigen::VectorXd& x) const {
  return internal::ProfileEnergy(quad_, plate_, x, nullptr);
}

double BezierPlate::EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  gradient->setZero(x.size());
  return internal::ProfileEnergy(quad_, plate_, x, gradient);
}

void BezierPlate::Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(x.size(), x.size());
  internal::AddProfileHessian(quad_, plate_, x, &dense);
  internal::AssignMasked(dense, pattern_, hessian);
}

StrainReport BezierPlate::Strains(const Eigen::VectorXd& x) const {
  return internal::PlateStrainReport(quad_, plate_, x, limits_.max_stretch, limits_.max_curvature);
}

Eigen::Vector2d BezierPlate::ProfilePoint(const Eigen::VectorXd& x, double u) const {
  const int n = spec_.control_points - 1;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  for (int p = 0; p <= n; ++p) point += Bernstein(n, p, u) * x.segment<2>(2 * p);
  return point;
}

Shape BezierPlate::ComputeShape(const Eigen::VectorXd& x) const {
  return internal::BuildPlateShape([this, &x](double u) { return ProfilePoint(x, u); },
                                   spec_.samples_along, spec_.width, spec_.samples_across);
}

GraspFrames BezierPlate::ComputeGraspFrames(const Eigen::VectorXd& m) const {
  // Both actuators hold an edge parallel to x2; A2 sits at (d, 0, 0), orientation as A1.
  GraspFrames frames;
  frames.X_OA2.translation() = Eigen::Vector3d(m[0], 0.0, 0.0);
  return frames;
}

double BezierPlate::force_scale() const {
  return plate_.BendingStiffness() / (spec_.length * spec_.length);
}

}  // namespace deformd::planner
