#include "deformd/planner/mechanics/plate_profile.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace deformd::planner::internal {
namespace {

using Vector4 = Eigen::Matrix<double, 4, 1>;
using Matrix4 = Eigen::Matrix<double, 4, 4>;

// S'(u_s), S''(u_s) of point s: sums over its consecutive entries.
void Derivatives(const ProfileQuadrature& quad, const Eigen::VectorXd& y, int s, Eigen::Vector2d* a,
                 Eigen::Vector2d* b) {
  const int K = quad.entries_per_point;
  const double* d1 = quad.d1.data() + s * K;
  const double* d2 = quad.d2.data() + s * K;
  const double* q = y.data() + 2 * quad.first[static_cast<std::size_t>(s)];
  double a1 = 0.0, a3 = 0.0, b1 = 0.0, b3 = 0.0;
  for (int k = 0; k < K; ++k) {
    a1 += d1[k] * q[2 * k];
    a3 += d1[k] * q[2 * k + 1];
    b1 += d2[k] * q[2 * k];
    b3 += d2[k] * q[2 * k + 1];
  }
  *a = Eigen::Vector2d(a1, a3);
  *b = Eigen::Vector2d(b1, b3);
}

// The scalars of Eq. 3's integrand f = h e² + h³/12 χ² at one point, from S' = a and S'' = b.
struct IntegrandTerms {
  double L2, h, c;           // L², h and h³/12, each weighted by its term's scale.
  double s, e, det;          // ‖a‖², e and det(a, b).
  double inv_s, g, g5, chi;  // 1/s, ‖a‖⁻³, ‖a‖⁻⁵ and χ = det·g.
};

IntegrandTerms Terms(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const PlateSection& plate,
                     double stretch_scale, double bend_scale) {
  IntegrandTerms t;
  t.L2 = plate.length * plate.length;
  t.h = plate.thickness * stretch_scale;
  t.c = plate.thickness * plate.thickness * plate.thickness / 12.0 * bend_scale;
  t.s = a.squaredNorm();
  t.e = (t.s - t.L2) / (2.0 * t.L2);
  t.det = a.x() * b.y() - a.y() * b.x();
  // ‖S'‖⁻³: the exponent 3/2 applies to ‖S'‖² (DESIGN.md §3). Powers of 1/s by products and one
  // square root: std::pow was a fifth of a cold Bézier solve.
  t.inv_s = 1.0 / t.s;
  t.g = t.inv_s / std::sqrt(t.s);
  t.g5 = t.g * t.inv_s;
  t.chi = t.det * t.g;
  return t;
}

// Integrand f of Eq. 3 at one point and its gradient with respect to z = (S'_1, S'_3, S''_1,
// S''_3). `stretch_scale` and `bend_scale` weight the two terms.
double Integrand(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const PlateSection& plate,
                 double stretch_scale, double bend_scale, Vector4* gradient) {
  const IntegrandTerms t = Terms(a, b, plate, stretch_scale, bend_scale);
  Vector4 de = Vector4::Zero();
  de.head<2>() = a / t.L2;
  Vector4 ddet(b.y(), -b.x(), -a.y(), a.x());
  Vector4 dg = Vector4::Zero();
  dg.head<2>() = -3.0 * t.g5 * a;
  const Vector4 dchi = t.g * ddet + t.det * dg;
  *gradient = 2.0 * t.h * t.e * de + 2.0 * t.c * t.chi * dchi;
  return t.h * t.e * t.e + t.c * t.chi * t.chi;
}

// Hessian (4×4, symmetric) of the integrand f with respect to z, written out: e depends on a = S'
// alone, det(a, b) is bilinear and ‖a‖⁻³ ignores b, so the bb block is the outer product of
// ∂χ/∂b alone.
Matrix4 IntegrandHessian(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         const PlateSection& plate, double stretch_scale, double bend_scale) {
  const IntegrandTerms t = Terms(a, b, plate, stretch_scale, bend_scale);
  const double L2 = t.L2, h = t.h, c = t.c, e = t.e, det = t.det, inv_s = t.inv_s, g = t.g,
               g5 = t.g5, chi = t.chi;
  // ∂det/∂a = (b3, -b1), ∂det/∂b = (-a3, a1); ∂g/∂a = -3 g5 a; ∂²g/∂a² = -3 g5 I + 15 g5/s a aᵀ.
  const double da1 = b.y(), da3 = -b.x();
  const double ga1 = -3.0 * g5 * a.x(), ga3 = -3.0 * g5 * a.y();
  const Vector4 dchi(g * da1 + det * ga1, g * da3 + det * ga3, -g * a.y(), g * a.x());
  const double q = 15.0 * g5 * inv_s * det;
  // χ's second derivatives: aa = ∂det ∂gᵀ + ∂g ∂detᵀ + det ∂²g; ab = g ∂²det + ∂g ∂det_bᵀ.
  const double caa11 = 2.0 * da1 * ga1 - 3.0 * g5 * det + q * a.x() * a.x();
  const double caa13 = da1 * ga3 + ga1 * da3 + q * a.x() * a.y();
  const double caa33 = 2.0 * da3 * ga3 - 3.0 * g5 * det + q * a.y() * a.y();
  const double cab11 = ga1 * -a.y(), cab13 = g + ga1 * a.x();
  const double cab31 = -g + ga3 * -a.y(), cab33 = ga3 * a.x();
  const double sh = 2.0 * h / (L2 * L2), se = 2.0 * h * e / L2, sc = 2.0 * c, sx = 2.0 * c * chi;
  Matrix4 H = sc * dchi * dchi.transpose();
  H(0, 0) += sh * a.x() * a.x() + se + sx * caa11;
  H(0, 1) += sh * a.x() * a.y() + sx * caa13;
  H(1, 1) += sh * a.y() * a.y() + se + sx * caa33;
  H(0, 2) += sx * cab11;
  H(0, 3) += sx * cab13;
  H(1, 2) += sx * cab31;
  H(1, 3) += sx * cab33;
  H(1, 0) = H(0, 1);
  H(2, 0) = H(0, 2);
  H(3, 0) = H(0, 3);
  H(2, 1) = H(1, 2);
  H(3, 1) = H(1, 3);
  return H;
}

double StretchWeight(const ProfileQuadrature& quad, int s) {
  return quad.stretch_weight.empty() ? quad.weight[s] : quad.stretch_weight[s];
}

}  // namespace

ProfileStrain StrainAt(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double length) {
  const double s = a.squaredNorm();
  ProfileStrain strain;
  strain.stretch = (s - length * length) / (2.0 * length * length);
  strain.curvature = (a.x() * b.y() - a.y() * b.x()) / (s * std::sqrt(s));
  return strain;
}

double ProfileEnergy(const ProfileQuadrature& quad, const PlateSection& plate,
                     const Eigen::VectorXd& y, Eigen::VectorXd* gradient) {
  const double factor = plate.EnergyFactor();
  const int K = quad.entries_per_point;
  double energy = 0.0;
  Eigen::Vector2d a, b;
  Vector4 dz;
  for (int s = 0; s < quad.num_points(); ++s) {
    Derivatives(quad, y, s, &a, &b);
    const double w = factor;
    energy += w * Integrand(a, b, plate, StretchWeight(quad, s), quad.weight[s], &dz);
    if (gradient == nullptr) continue;
    const double* d1 = quad.d1.data() + s * K;
    const double* d2 = quad.d2.data() + s * K;
    double* g = gradient->data() + 2 * quad.first[static_cast<std::size_t>(s)];
    for (int k = 0; k < K; ++k) {
      g[2 * k] += w * (d1[k] * dz[0] + d2[k] * dz[2]);
      g[2 * k + 1] += w * (d1[k] * dz[1] + d2[k] * dz[3]);
    }
  }
  return energy;
}

void AddProfileHessian(const ProfileQuadrature& quad, const PlateSection& plate,
                       const Eigen::VectorXd& y, Eigen::MatrixXd* hessian,
                       Eigen::VectorXd* gradient) {
  const double factor = plate.EnergyFactor();
  const int N = quad.num_entries;
  const int K = quad.entries_per_point;
  // By component pairs over the control entries Q_p = (x1, x3): rows of `blocks` are the xx, xz
  // and zz blocks (K rows each; xz has x1 rows and x3 columns, zx is its transpose) of the points'
  // K entries. z = (S'_1, S'_3, S''_1, S''_3) and ∂z/∂Q_{p,c} is d1_p at S'_c and d2_p at S''_c,
  // so a point adds d1_q·w1_p + d2_q·w2_p to entry (p, q) of block (c, c'), with
  // w1 = d1·hz(c, c') + d2·hz(2+c, c') and w2 = d1·hz(c, 2+c') + d2·hz(2+c, 2+c'). A run of points
  // on the same entries is one product: blocks += W1·D1ᵀ + W2·D2ᵀ, D1 and D2 their K×points
  // basis derivatives.
  Eigen::MatrixXd hxx = Eigen::MatrixXd::Zero(N, N), hxz = Eigen::MatrixXd::Zero(N, N),
                  hzz = Eigen::MatrixXd::Zero(N, N);
  Eigen::MatrixXd w1(3 * K, quad.num_points()), w2(3 * K, quad.num_points());
  Eigen::MatrixXd blocks(3 * K, K);
  Eigen::Vector2d a, b;
  Vector4 dz;
  const int pairs[3][2] = {{0, 0}, {0, 1}, {1, 1}};
  int run_start = 0;
  for (int s = 0; s < quad.num_points(); ++s) {
    Derivatives(quad, y, s, &a, &b);
    const Matrix4 hz =
        factor * IntegrandHessian(a, b, plate, StretchWeight(quad, s), quad.weight[s]);
    const double* d1 = quad.d1.data() + s * K;
    const double* d2 = quad.d2.data() + s * K;
    const int f = quad.first[static_cast<std::size_t>(s)];
    if (gradient != nullptr) {
      Integrand(a, b, plate, StretchWeight(quad, s), quad.weight[s], &dz);
      double* g = gradient->data() + 2 * f;
      for (int k = 0; k < K; ++k) {
        g[2 * k] += factor * (d1[k] * dz[0] + d2[k] * dz[2]);
        g[2 * k + 1] += factor * (d1[k] * dz[1] + d2[k] * dz[3]);
      }
    }
    for (int pair = 0; pair < 3; ++pair) {
      const int c = pairs[pair][0], cc = pairs[pair][1];
      const double m11 = hz(c, cc), m21 = hz(2 + c, cc), m12 = hz(c, 2 + cc),
                   m22 = hz(2 + c, 2 + cc);
      double* c1 = w1.col(s).data() + pair * K;
      double* c2 = w2.col(s).data() + pair * K;
      for (int k = 0; k < K; ++k) {
        c1[k] = d1[k] * m11 + d2[k] * m21;
        c2[k] = d1[k] * m12 + d2[k] * m22;
      }
    }
    const bool run_ends =
        s + 1 == quad.num_points() || quad.first[static_cast<std::size_t>(s + 1)] != f;
    if (!run_ends) continue;
    const int count = s + 1 - run_start;
    const Eigen::Map<const Eigen::MatrixXd> D1(quad.d1.data() + run_start * K, K, count);
    const Eigen::Map<const Eigen::MatrixXd> D2(quad.d2.data() + run_start * K, K, count);
    blocks.noalias() = w1.middleCols(run_start, count) * D1.transpose();
    blocks.noalias() += w2.middleCols(run_start, count) * D2.transpose();
    hxx.block(f, f, K, K) += blocks.topRows(K);
    hxz.block(f, f, K, K) += blocks.middleRows(K, K);
    hzz.block(f, f, K, K) += blocks.bottomRows(K);
    run_start = s + 1;
  }
  for (int q = 0; q < N; ++q) {
    for (int p = 0; p < N; ++p) {
      (*hessian)(2 * p, 2 * q) += hxx(p, q);
      (*hessian)(2 * p, 2 * q + 1) += hxz(p, q);
      (*hessian)(2 * p + 1, 2 * q) += hxz(q, p);
      (*hessian)(2 * p + 1, 2 * q + 1) += hzz(p, q);
    }
  }
}

void ScaleEntriesAgainstStretch(const ProfileQuadrature& quad, double length,
                                const std::vector<int>& entries, Eigen::VectorXd* y) {
  const int count = static_cast<int>(entries.size());
  if (count == 0) return;
  std::vector<int> column(static_cast<std::size_t>(quad.num_entries), -1);
  for (int c = 0; c < count; ++c)
    column[static_cast<std::size_t>(entries[static_cast<std::size_t>(c)])] = c;
  const double L2 = length * length;
  Eigen::MatrixXd normal(count, count);
  Eigen::VectorXd rhs(count), row(count);
  Eigen::Vector2d a, b;
  for (int iteration = 0; iteration < 4; ++iteration) {
    normal.setZero();
    rhs.setZero();
    for (int s = 0; s < quad.num_points(); ++s) {
      const double w = StretchWeight(quad, s);
      if (!(w > 0.0)) continue;
      Derivatives(quad, *y, s, &a, &b);
      const double e = (a.squaredNorm() - L2) / (2.0 * L2);
      // ∂e/∂σ_p at σ = 1: S'·(φ'_p Q_p) / L².
      row.setZero();
      const int k0 = s * quad.entries_per_point;
      for (int k = k0; k < k0 + quad.entries_per_point; ++k) {
        const int p = quad.first[static_cast<std::size_t>(s)] + (k - k0);
        const int c = column[static_cast<std::size_t>(p)];
        if (c < 0) continue;
        const Eigen::Vector2d q(y->coeff(2 * p), y->coeff(2 * p + 1));
        row[c] += quad.d1[k] * a.dot(q) / L2;
      }
      normal.noalias() += w * row * row.transpose();
      rhs.noalias() -= w * e * row;
    }
    normal.diagonal().array() += 1e-12 * (normal.diagonal().maxCoeff() + 1e-300);
    const Eigen::VectorXd step = normal.ldlt().solve(rhs);
    if (!step.allFinite()) return;
    for (int c = 0; c < count; ++c) {
      const int p = entries[static_cast<std::size_t>(c)];
      y->segment<2>(2 * p) *= 1.0 + std::clamp(step[c], -0.5, 0.5);
    }
  }
}

void ReduceStretch(const ProfileQuadrature& quad, double length, const std::vector<int>& entries,
                   Eigen::VectorXd* y) {
  const int count = 2 * static_cast<int>(entries.size());
  if (count == 0) return;
  std::vector<int> column(static_cast<std::size_t>(quad.num_entries), -1);
  for (std::size_t c = 0; c < entries.size(); ++c) {
    column[static_cast<std::size_t>(entries[c])] = 2 * static_cast<int>(c);
  }
  std::vector<int> points;  // the stretching points.
  for (int s = 0; s < quad.num_points(); ++s) {
    if (StretchWeight(quad, s) > 0.0) points.push_back(s);
  }
  const double L2 = length * length;
  // Rows √w·∂e/∂Q (∂e/∂Q_p = φ'_p S' / L²) and residuals √w·e of the stretching points.
  Eigen::MatrixXd jacobian(static_cast<Eigen::Index>(points.size()), count);
  Eigen::VectorXd residual(jacobian.rows());
  Eigen::MatrixXd normal(count, count);
  Eigen::Vector2d a, b;
  for (int iteration = 0; iteration < 3; ++iteration) {
    jacobian.setZero();
    for (Eigen::Index i = 0; i < jacobian.rows(); ++i) {
      const int s = points[static_cast<std::size_t>(i)];
      const double root = std::sqrt(StretchWeight(quad, s));
      Derivatives(quad, *y, s, &a, &b);
      residual[i] = root * (a.squaredNorm() - L2) / (2.0 * L2);
      const int k0 = s * quad.entries_per_point;
      for (int k = k0; k < k0 + quad.entries_per_point; ++k) {
        const int c =
            column[static_cast<std::size_t>(quad.first[static_cast<std::size_t>(s)] + (k - k0))];
        if (c >= 0) jacobian.row(i).segment<2>(c) += (root * quad.d1[k] / L2) * a.transpose();
      }
    }
    normal.setZero();
    normal.selfadjointView<Eigen::Lower>().rankUpdate(jacobian.transpose());
    // Levenberg-Marquardt damping: directions the stretch does not see stay where they are.
    normal.diagonal().array() += 1e-6 * normal.diagonal().maxCoeff() + 1e-300;
    const Eigen::VectorXd step =
        normal.selfadjointView<Eigen::Lower>().ldlt().solve(-(jacobian.transpose() * residual));
    if (!step.allFinite()) return;
    for (std::size_t c = 0; c < entries.size(); ++c) {
      y->segment<2>(2 * entries[c]) += step.segment<2>(2 * static_cast<Eigen::Index>(c));
    }
  }
}

ProfileStrain LargestStrains(const ProfileQuadrature& quad, const PlateSection& plate,
                             const Eigen::VectorXd& y) {
  ProfileStrain largest;
  Eigen::Vector2d a, b;
  for (int s = 0; s < quad.num_points(); ++s) {
    Derivatives(quad, y, s, &a, &b);
    const ProfileStrain here = StrainAt(a, b, plate.length);
    // Each strain where its term is integrated: under reduced integration the stretch between
    // the stretching points is not what the energy sees.
    if (StretchWeight(quad, s) > 0.0)
      largest.stretch = std::max(largest.stretch, std::abs(here.stretch));
    if (quad.weight[s] > 0.0)
      largest.curvature = std::max(largest.curvature, std::abs(here.curvature));
  }
  return largest;
}

}  // namespace deformd::planner::internal

namespace deformd::planner::internal {

Shape BuildPlateShape(const std::function<Eigen::Vector2d(double)>& profile, int along,
                      double width, int across) {
  Shape shape;
  shape.vertices.reserve(static_cast<std::size_t>(along * across));
  for (int i = 0; i < along; ++i) {
    const Eigen::Vector2d point = profile(static_cast<double>(i) / (along - 1));
    for (int j = 0; j < across; ++j) {
      const double x2 = width * (static_cast<double>(j) / (across - 1) - 0.5);
      shape.vertices.emplace_back(point.x(), x2, point.y());
    }
  }
  shape.samples = shape.vertices;
  shape.triangles.reserve(static_cast<std::size_t>(2 * (along - 1) * (across - 1)));
  for (int i = 0; i + 1 < along; ++i) {
    for (int j = 0; j + 1 < across; ++j) {
      const int v00 = i * across + j, v01 = v00 + 1, v10 = v00 + across, v11 = v10 + 1;
      // Normal +x3 for the flat plate: (x1 step) × (x2 step).
      shape.triangles.emplace_back(v00, v10, v11);
      shape.triangles.emplace_back(v00, v11, v01);
    }
  }
  shape.UpdateBounds();
  return shape;
}

void AssignMasked(const Eigen::MatrixXd& dense, const Eigen::Matrix<bool, -1, -1>& mask,
                  Eigen::SparseMatrix<double>* sparse) {
  const Eigen::Index n = dense.rows();
  const Eigen::Index nnz = mask.count();
  bool same_pattern = sparse->rows() == n && sparse->cols() == n && sparse->nonZeros() == nnz &&
                      sparse->isCompressed();
  for (Eigen::Index c = 0; same_pattern && c < n; ++c) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(*sparse, c); it; ++it) {
      if (!mask(it.row(), c)) {
        same_pattern = false;
        break;
      }
      it.valueRef() = dense(it.row(), c);
    }
  }
  if (!same_pattern) {
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(nnz));
    for (Eigen::Index c = 0; c < n; ++c) {
      for (Eigen::Index r = 0; r < n; ++r) {
        if (mask(r, c))
          triplets.emplace_back(static_cast<int>(r), static_cast<int>(c), dense(r, c));
      }
    }
    sparse->resize(n, n);
    sparse->setFromTriplets(triplets.begin(), triplets.end());
    sparse->makeCompressed();
  }
}

}  // namespace deformd::planner::internal

namespace deformd::planner::internal {

StrainReport PlateStrainReport(const ProfileQuadrature& quad, const PlateSection& plate,
                               const Eigen::VectorXd& y, double max_stretch, double max_curvature) {
  const ProfileStrain largest = LargestStrains(quad, plate, y);
  StrainReport report;
  report.max_stretch = largest.stretch;
  report.max_curvature = largest.curvature;
  report.stretch_limit = max_stretch;
  report.curvature_limit = max_curvature;
  return report;
}

}  // namespace deformd::planner::internal
