#include "deformd/planner/mechanics/elastic_rod.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/bent_curve.h"

namespace deformd::planner {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Matrix4 = Eigen::Matrix4d;
using Vector4 = Eigen::Vector4d;
using Vector3 = Eigen::Vector3d;

// R2(q) = |q|²·R(q/|q|), quadratic in q = (w, x, y, z).
Eigen::Matrix3d Rotation2(const Vector4& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Eigen::Matrix3d R;
  R << w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y), 2 * (x * y + w * z),
      w * w - x * x + y * y - z * z, 2 * (y * z - w * x), 2 * (x * z - w * y), 2 * (y * z + w * x),
      w * w - x * x - y * y + z * z;
  return R;
}

// p = conj(a) ⊗ b, bilinear: R(p) = R(a)ᵀ R(b).
Vector4 ConjugateProduct(const Vector4& a, const Vector4& b) {
  const Vector3 av = a.tail<3>(), bv = b.tail<3>();
  Vector4 p;
  p[0] = a[0] * b[0] + av.dot(bv);
  p.tail<3>() = a[0] * bv - b[0] * av - av.cross(bv);
  return p;
}

// Constant tensors by polarisation: R2_jk(q) = qᵀ N[j][k] q and p_i(a, b) = aᵀ M[i] b.
struct Tensors {
  std::array<std::array<Matrix4, 3>, 3> N;
  std::array<Matrix4, 4> M;
  Tensors() {
    const Matrix4 I = Matrix4::Identity();
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) {
        for (int a = 0; a < 4; ++a) {
          for (int b = 0; b < 4; ++b) {
            const double both = Rotation2(I.col(a) + I.col(b))(j, k);
            const double ra = Rotation2(I.col(a))(j, k), rb = Rotation2(I.col(b))(j, k);
            N[j][k](a, b) = a == b ? ra : 0.5 * (both - ra - rb);
          }
        }
      }
    }
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        const Vector4 p = ConjugateProduct(I.col(a), I.col(b));
        for (int i = 0; i < 4; ++i) M[i](a, b) = p[i];
      }
    }
  }
};

const Tensors& T() {
  static const Tensors tensors;
  return tensors;
}

Vector4 AxisAngleQuaternion(const Vector3& r) {
  const double angle = r.norm();
  const Eigen::Quaterniond q = angle > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle))
                                           : Eigen::Quaterniond::Identity();
  return Vector4(q.w(), q.x(), q.y(), q.z());
}

}  // namespace

ElasticRod::ElasticRod(const ObjectSpec& spec) : spec_(spec) {
  DEFORMD_REQUIRE(
      spec.type == ModelType::kElasticRod,
      "type must be elastic_rod for an ElasticRod, got " + std::string(ModelTypeName(spec.type)));
  ValidateObjectSpec(spec_);
  limits_ = DeriveElasticLimits(spec_);
  edges_ = spec_.segments;
  rest_length_ = spec_.length / edges_;
  const double r = spec_.radius, E = spec_.youngs_modulus;
  const double G = E / (2.0 * (1.0 + spec_.poisson_ratio));
  const double area = kPi * r * r;
  EA_ = E * area;
  GA_ = G * area;
  EI_ = E * kPi * r * r * r * r / 4.0;
  GJ_ = G * kPi * r * r * r * r / 2.0;
  gauge_ = EI_ / rest_length_;
  for (int c = 0; c < 3; ++c) fixed_.push_back(node_offset(0) + c);
  for (int c = 0; c < 3; ++c) fixed_.push_back(node_offset(edges_) + c);
  for (int c = 0; c < 4; ++c) fixed_.push_back(frame_offset(0) + c);
  for (int c = 0; c < 4; ++c) fixed_.push_back(frame_offset(edges_ + 1) + c);
  std::sort(fixed_.begin(), fixed_.end());
  // The Hessian's pattern and, for each entry Evaluate emits, its slot in the value array.
  std::vector<Eigen::Triplet<double>> triplets;
  HessianSink sink;
  sink.triplets = &triplets;
  Evaluate(RestState(), nullptr, &sink);
  pattern_.resize(num_coordinates(), num_coordinates());
  pattern_.setFromTriplets(triplets.begin(), triplets.end());
  pattern_.makeCompressed();
  pattern_.coeffs().setZero();
  slots_.reserve(triplets.size());
  for (const Eigen::Triplet<double>& entry : triplets) {
    const int* inner = pattern_.innerIndexPtr();
    const int begin = pattern_.outerIndexPtr()[entry.col()],
              end = pattern_.outerIndexPtr()[entry.col() + 1];
    slots_.push_back(
        static_cast<int>(std::lower_bound(inner + begin, inner + end, entry.row()) - inner));
  }
}

Eigen::VectorXd ElasticRod::RestState() const {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(num_coordinates());
  for (int i = 0; i <= edges_; ++i) x[node_offset(i)] = rest_length_ * i;
  for (int j = 0; j <= edges_ + 1; ++j) x[frame_offset(j)] = 1.0;
  return x;
}

void ElasticRod::ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const {
  x->segment<3>(node_offset(0)).setZero();
  x->segment<4>(frame_offset(0)) = Vector4(1.0, 0.0, 0.0, 0.0);
  x->segment<3>(node_offset(edges_)) = m.head<3>();
  x->segment<4>(frame_offset(edges_ + 1)) = AxisAngleQuaternion(m.tail<3>());
}

Eigen::VectorXd ElasticRod::InitialGuess(const Eigen::VectorXd& m) const {
  // Nodes at equal arc length on a curve of length L from the origin along x1 to ξ along R·x1,
  // bulged like a first buckling mode when the ends are pushed together; edge frames slerped
  // from the identity to R and turned onto their edges.
  const Vector4 qe = AxisAngleQuaternion(m.tail<3>());
  const Eigen::Quaterniond end(qe[0], qe[1], qe[2], qe[3]);
  const internal::BentCurve curve =
      internal::MakeBentCurve(m.head<3>(), Vector3::UnitX(), end * Vector3::UnitX(),
                              Vector3::UnitZ(), spec_.length, edges_ + 1);
  Eigen::VectorXd x(num_coordinates());
  for (int i = 0; i <= edges_; ++i)
    x.segment<3>(node_offset(i)) = curve.points[static_cast<std::size_t>(i)];
  for (int e = 0; e < edges_; ++e) {
    const Eigen::Quaterniond turned = Eigen::Quaterniond::Identity().slerp((e + 0.5) / edges_, end);
    const Vector3 edge = x.segment<3>(node_offset(e + 1)) - x.segment<3>(node_offset(e));
    const Eigen::Quaterniond q =
        Eigen::Quaterniond::FromTwoVectors(turned * Vector3::UnitX(), edge) * turned;
    x.segment<4>(frame_offset(e + 1)) = Vector4(q.w(), q.x(), q.y(), q.z());
  }
  ApplyConstraint(m, &x);
  return x;
}

// Over 80 lines: three energy terms in one order, so Energy() equals EnergyAndGradient() bitwise.
double ElasticRod::Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient,
                            HessianSink* hessian) const {
  const Tensors& t = T();
  const double l0 = rest_length_;
  double energy = 0.0;
  // The energy's value takes the same operations whatever is asked for, so the line search's
  // Energy() equals EnergyAndGradient() to the last bit; the derivatives only when asked.
  // Stretch and shear per edge; local variables z = (q_e (4), d (3)), d = x_{e+1} - x_e.
  const double shear[3] = {EA_, GA_, GA_};
  for (int e = 0; e < edges_; ++e) {
    const int iq = frame_offset(e + 1), ia = node_offset(e), ib = node_offset(e + 1);
    const Vector4 q = x.segment<4>(iq);
    const Vector3 d = x.segment<3>(ib) - x.segment<3>(ia);
    const double n = q.squaredNorm();
    Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
    Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
    Eigen::Matrix<double, 7, 1> dw = Eigen::Matrix<double, 7, 1>::Zero();
    Eigen::Matrix<double, 7, 7> d2w = Eigen::Matrix<double, 7, 7>::Zero();
    dw.head<4>() = 2.0 * q;
    if (hessian != nullptr) d2w.topLeftCorner<4, 4>() = 2.0 * Matrix4::Identity();
    const Eigen::Matrix3d R2 = Rotation2(q);
    for (int k = 0; k < 3; ++k) {
      Matrix4 Mk = Matrix4::Zero();
      for (int j = 0; j < 3; ++j) Mk += d[j] * t.N[j][k];
      const Vector4 Mq = Mk * q;
      const double u = q.dot(Mq);
      const double f = u / n;
      const double phi = f / l0 - (k == 0 ? 1.0 : 0.0);
      energy += 0.5 * l0 * shear[k] * phi * phi;
      if (gradient == nullptr && hessian == nullptr) continue;
      Eigen::Matrix<double, 7, 1> du;
      du.head<4>() = 2.0 * Mq;
      du.tail<3>() = R2.col(k);
      const Eigen::Matrix<double, 7, 1> df = (du - f * dw) / n;
      g += shear[k] * phi * df;  // l0·c·φ·∇φ with ∇φ = ∇f / l0.
      if (hessian == nullptr) continue;
      Eigen::Matrix<double, 7, 7> d2u = Eigen::Matrix<double, 7, 7>::Zero();
      d2u.topLeftCorner<4, 4>() = 2.0 * Mk;
      for (int j = 0; j < 3; ++j) {
        d2u.block<4, 1>(0, 4 + j) = 2.0 * t.N[j][k] * q;
        d2u.block<1, 4>(4 + j, 0) = (2.0 * t.N[j][k] * q).transpose();
      }
      const Eigen::Matrix<double, 7, 7> d2f =
          (d2u - df * dw.transpose() - dw * df.transpose() - f * d2w) / n;
      H += shear[k] * (df * df.transpose() / l0 + phi * d2f);
    }
    if (gradient != nullptr) {
      gradient->segment<4>(iq) += g.head<4>();
      gradient->segment<3>(ib) += g.tail<3>();
      gradient->segment<3>(ia) -= g.tail<3>();
    }
    if (hessian != nullptr) {
      // z → (q, x_a, x_b): d = x_b - x_a.
      const int index[3] = {iq, ia, ib};
      const int size[3] = {4, 3, 3};
      const int start[3] = {0, 4, 4};
      const double sign[3] = {1.0, -1.0, 1.0};
      for (int p = 0; p < 3; ++p)
        for (int s = 0; s < 3; ++s)
          for (int r = 0; r < size[p]; ++r)
            for (int c = 0; c < size[s]; ++c)
              hessian->Add(index[p] + r, index[s] + c,
                           sign[p] * sign[s] * H(start[p] + r, start[s] + c));
    }
  }
  // Bending and twist per joint between frames j and j+1; local z = (q_j, q_{j+1}).
  const double stiffness[3] = {GJ_, EI_, EI_};
  for (int j = 0; j <= edges_; ++j) {
    const double ell = (j == 0 || j == edges_) ? 0.5 * l0 : l0;
    const int ia = frame_offset(j), ib = frame_offset(j + 1);
    const Vector4 a = x.segment<4>(ia), b = x.segment<4>(ib);
    const double na = a.squaredNorm(), nb = b.squaredNorm();
    const Vector4 p = ConjugateProduct(a, b);
    const double w = na * nb;
    if (gradient == nullptr && hessian == nullptr) {
      for (int k = 1; k <= 3; ++k) {
        const double omega = 2.0 * (p[0] * p[k] / w) / ell;
        energy += 0.5 * ell * stiffness[k - 1] * omega * omega;
      }
      continue;
    }
    std::array<Eigen::Matrix<double, 8, 1>, 4> dp;
    for (int i = 0; i < 4; ++i) {
      dp[i].head<4>() = t.M[i] * b;
      dp[i].tail<4>() = t.M[i].transpose() * a;
    }
    Eigen::Matrix<double, 8, 1> dw;
    dw.head<4>() = 2.0 * a * nb;
    dw.tail<4>() = 2.0 * b * na;
    Eigen::Matrix<double, 8, 8> d2w;
    if (hessian != nullptr) {
      d2w.topLeftCorner<4, 4>() = 2.0 * nb * Matrix4::Identity();
      d2w.bottomRightCorner<4, 4>() = 2.0 * na * Matrix4::Identity();
      d2w.topRightCorner<4, 4>() = 4.0 * a * b.transpose();
      d2w.bottomLeftCorner<4, 4>() = 4.0 * b * a.transpose();
    }
    Eigen::Matrix<double, 8, 1> g = Eigen::Matrix<double, 8, 1>::Zero();
    Eigen::Matrix<double, 8, 8> H = Eigen::Matrix<double, 8, 8>::Zero();
    for (int k = 1; k <= 3; ++k) {
      const double u = p[0] * p[k];
      const double f = u / w;
      const double omega = 2.0 * f / ell;  // Ω_k, ∇Ω = 2∇f/ℓ.
      const double c = stiffness[k - 1];
      energy += 0.5 * ell * c * omega * omega;
      const Eigen::Matrix<double, 8, 1> du = p[0] * dp[k] + p[k] * dp[0];
      const Eigen::Matrix<double, 8, 1> df = (du - f * dw) / w;
      g += 2.0 * c * omega * df;
      if (hessian == nullptr) continue;
      Eigen::Matrix<double, 8, 8> d2u = dp[0] * dp[k].transpose() + dp[k] * dp[0].transpose();
      d2u.topRightCorner<4, 4>() += p[0] * t.M[k] + p[k] * t.M[0];
      d2u.bottomLeftCorner<4, 4>() += (p[0] * t.M[k] + p[k] * t.M[0]).transpose();
      const Eigen::Matrix<double, 8, 8> d2f =
          (d2u - df * dw.transpose() - dw * df.transpose() - f * d2w) / w;
      H += c * (4.0 / ell * df * df.transpose() + 2.0 * omega * d2f);
    }
    if (gradient != nullptr) {
      gradient->segment<4>(ia) += g.head<4>();
      gradient->segment<4>(ib) += g.tail<4>();
    }
    if (hessian != nullptr) {
      const int index[2] = {ia, ib};
      for (int P = 0; P < 2; ++P)
        for (int S = 0; S < 2; ++S)
          for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
              hessian->Add(index[P] + r, index[S] + c, H(4 * P + r, 4 * S + c));
    }
  }
  // Gauge of every quaternion: ½k_g(|q|² - 1)².
  for (int j = 0; j <= edges_ + 1; ++j) {
    const int iq = frame_offset(j);
    const Vector4 q = x.segment<4>(iq);
    const double s = q.squaredNorm() - 1.0;
    energy += 0.5 * gauge_ * s * s;
    if (gradient != nullptr) gradient->segment<4>(iq) += 2.0 * gauge_ * s * q;
    if (hessian != nullptr) {
      const Matrix4 H = gauge_ * (4.0 * q * q.transpose() + 2.0 * s * Matrix4::Identity());
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) hessian->Add(iq + r, iq + c, H(r, c));
    }
  }
  return energy;
}

double ElasticRod::Energy(const Eigen::VectorXd& x) const { return Evaluate(x, nullptr, nullptr); }

double ElasticRod::EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  gradient->setZero(x.size());
  return Evaluate(x, gradient, nullptr);
}

void ElasticRod::Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const {
  // Into the pattern found at construction: the k-th entry Evaluate emits goes to slot
  // slots_[k] of the value array (entries that meet at one place are summed).
  if (hessian->rows() != pattern_.rows() || hessian->nonZeros() != pattern_.nonZeros() ||
      !hessian->isCompressed()) {
    *hessian = pattern_;
  }
  double* values = hessian->valuePtr();
  std::fill(values, values + hessian->nonZeros(), 0.0);
  HessianSink sink;
  sink.values = values;
  sink.slots = slots_.data();
  Evaluate(x, nullptr, &sink);
}

StrainReport ElasticRod::Strains(const Eigen::VectorXd& x) const {
  StrainReport report;
  report.stretch_limit = limits_.max_stretch;
  report.curvature_limit = limits_.max_curvature;
  for (int e = 0; e < edges_; ++e) {
    const Vector4 q = x.segment<4>(frame_offset(e + 1));
    const Vector3 d = x.segment<3>(node_offset(e + 1)) - x.segment<3>(node_offset(e));
    const double axial = (Rotation2(q).transpose() * d)[0] / (q.squaredNorm() * rest_length_) - 1.0;
    report.max_stretch = std::max(report.max_stretch, std::abs(axial));
  }
  for (int j = 0; j <= edges_; ++j) {
    const double ell = (j == 0 || j == edges_) ? 0.5 * rest_length_ : rest_length_;
    const Vector4 a = x.segment<4>(frame_offset(j)), b = x.segment<4>(frame_offset(j + 1));
    const Vector4 p = ConjugateProduct(a, b);
    const double scale = 2.0 * p[0] / (a.squaredNorm() * b.squaredNorm() * ell);
    report.max_curvature = std::max(report.max_curvature, std::abs(scale) * p.tail<2>().norm());
  }
  return report;
}

Shape ElasticRod::ComputeShape(const Eigen::VectorXd& x) const {
  // A ring of samples_across points of radius r around every node, in the frame of the adjacent
  // edge (the clamps at the ends); the mesh is the tube between rings.
  const int ring = spec_.samples_across;
  Shape shape;
  for (int i = 0; i <= edges_; ++i) {
    const int frame = i == 0 ? 0 : (i == edges_ ? edges_ + 1 : i);
    const Vector4 q = x.segment<4>(frame_offset(frame));
    const Eigen::Matrix3d R = Rotation2(q) / q.squaredNorm();
    for (int k = 0; k < ring; ++k) {
      const double angle = 2.0 * kPi * k / ring;
      shape.vertices.push_back(x.segment<3>(node_offset(i)) +
                               spec_.radius *
                                   (std::cos(angle) * R.col(1) + std::sin(angle) * R.col(2)));
    }
  }
  shape.samples = shape.vertices;
  for (int i = 0; i < edges_; ++i) {
    for (int k = 0; k < ring; ++k) {
      const int a = i * ring + k, b = i * ring + (k + 1) % ring, c = a + ring, d = b + ring;
      shape.triangles.emplace_back(a, c, d);
      shape.triangles.emplace_back(a, d, b);
    }
  }
  shape.UpdateBounds();
  return shape;
}

GraspFrames ElasticRod::ComputeGraspFrames(const Eigen::VectorXd& m) const {
  GraspFrames frames;
  frames.X_OA2.translation() = m.head<3>();
  const Vector4 q = AxisAngleQuaternion(m.tail<3>());
  frames.X_OA2.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  return frames;
}

double ElasticRod::force_scale() const { return EI_ / (spec_.length * spec_.length); }

}  // namespace deformd::planner
