#include "deformd/planner/mechanics/spring_pipe.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "deformd/planner/check.h"
#include "deformd/planner/mechanics/bent_curve.h"

namespace deformd::planner {
namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

// Rotation of the end face: tangent (cos θ cos φ, cos θ sin φ, sin θ), no twist.
Matrix3 EndRotation(double theta, double phi) {
  return (Eigen::AngleAxisd(phi, Vector3::UnitZ()) * Eigen::AngleAxisd(-theta, Vector3::UnitY()))
      .toRotationMatrix();
}

// cos of the angle between u and v and its gradient (6) in (u, v).
double CosineDerivatives(const Vector3& u, const Vector3& v, Eigen::Matrix<double, 6, 1>* g) {
  const double A = u.norm(), B = v.norm();
  const double c = u.dot(v) / (A * B);
  g->head<3>() = v / (A * B) - c * u / (A * A);
  g->tail<3>() = u / (A * B) - c * v / (B * B);
  return c;
}

// Adds sign·M into a 3×3 block of a value array whose three columns start at values[slot[0..2]]
// (a block's rows are adjacent in each column).
inline void AddBlock(const Matrix3& M, double sign, double* values, const int* slot) {
  for (int c = 0; c < 3; ++c) {
    double* column = values + slot[c];
    column[0] += sign * M(0, c);
    column[1] += sign * M(1, c);
    column[2] += sign * M(2, c);
  }
}

double Cosine(const Vector3& u, const Vector3& v) {
  return u.dot(v) / std::sqrt(u.squaredNorm() * v.squaredNorm());
}

}  // namespace

// Over 80 lines: the lattice's commented phases (points, springs, Hessian slots) on one index.
SpringPipe::SpringPipe(const ObjectSpec& spec) : spec_(spec) {
  DEFORMD_REQUIRE(
      spec.type == ModelType::kSpringPipe,
      "type must be spring_pipe for a SpringPipe, got " + std::string(ModelTypeName(spec.type)));
  ValidateObjectSpec(spec_);
  limits_ = DeriveElasticLimits(spec_);
  const int n1 = spec_.lattice_n1, n2 = spec_.lattice_n2, n3 = spec_.lattice_n3;
  const double L1 = spec_.length, L2 = spec_.width, L3 = spec_.thickness;
  const double E = spec_.youngs_modulus, nu = spec_.poisson_ratio;
  num_points_ = n1 * n2 * n3;
  k_lin_ = (n1 - 1.0) / (n2 * n3) * L2 * L3 / L1 * E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
  k_ang_ = L1 * L2 * L3 / (2.0 * (n1 - 1.0) * (n2 - 1.0)) * E / (1.0 + nu);
  const double a1 = L1 / (n1 - 1), a2 = L2 / (n2 - 1), a3 = L3 / (n3 - 1);
  rest_.resize(3 * num_points_);
  for (int i = 0; i < n1; ++i) {
    for (int j = 0; j < n2; ++j) {
      for (int k = 0; k < n3; ++k) {
        rest_.segment<3>(3 * PointIndex(i, j, k)) =
            Vector3(i * a1, j * a2 - 0.5 * L2, k * a3 - 0.5 * L3);
      }
    }
  }
  // Each point: springs to its +x1, +x2, +x3 neighbours (so 6 per interior point), and 3 angular
  // springs between its edges along (x1, x2), (x2, x3), (x3, x1), taken forward where it can.
  const int dims[3] = {n1, n2, n3};
  const double spacing[3] = {a1, a2, a3};
  for (int i = 0; i < n1; ++i) {
    for (int j = 0; j < n2; ++j) {
      for (int k = 0; k < n3; ++k) {
        const int ijk[3] = {i, j, k};
        int neighbour[3];
        for (int axis = 0; axis < 3; ++axis) {
          int q[3] = {i, j, k};
          const bool forward = ijk[axis] + 1 < dims[axis];
          q[axis] += forward ? 1 : -1;
          neighbour[axis] = PointIndex(q[0], q[1], q[2]);
          if (forward) linear_.push_back({PointIndex(i, j, k), neighbour[axis], spacing[axis]});
        }
        for (int axis = 0; axis < 3; ++axis) {
          angular_.push_back({PointIndex(i, j, k), neighbour[axis], neighbour[(axis + 1) % 3]});
        }
      }
    }
  }
  for (int j = 0; j < n2; ++j) {
    for (int k = 0; k < n3; ++k) {
      for (int i : {0, n1 - 1}) {
        for (int c = 0; c < 3; ++c) fixed_.push_back(3 * PointIndex(i, j, k) + c);
      }
    }
  }
  std::sort(fixed_.begin(), fixed_.end());
  // The Hessian pattern and, per spring, where each local entry lands in its value array.
  std::vector<Eigen::Triplet<double>> triplets;
  auto add_block = [&triplets](const int* points, int count) {
    for (int p = 0; p < count; ++p)
      for (int q = 0; q < count; ++q)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c)
            triplets.emplace_back(3 * points[p] + r, 3 * points[q] + c, 0.0);
  };
  for (const LinearSpring& s : linear_) {
    const int points[2] = {s.a, s.b};
    add_block(points, 2);
  }
  for (const AngularSpring& s : angular_) {
    const int points[3] = {s.center, s.a, s.b};
    add_block(points, 3);
  }
  pattern_.resize(3 * num_points_, 3 * num_points_);
  pattern_.setFromTriplets(triplets.begin(), triplets.end());
  pattern_.makeCompressed();
  auto slot = [this](int r, int c) {
    const int* inner = pattern_.innerIndexPtr();
    const int begin = pattern_.outerIndexPtr()[c], end = pattern_.outerIndexPtr()[c + 1];
    return static_cast<int>(std::lower_bound(inner + begin, inner + end, r) - inner);
  };
  // A 3×3 block's three rows are adjacent in each of its columns: one slot per block column.
  auto add_slots = [&](const int* points, int count, std::vector<int>* slots) {
    for (int p = 0; p < count; ++p)
      for (int q = 0; q < count; ++q)
        for (int c = 0; c < 3; ++c) slots->push_back(slot(3 * points[p], 3 * points[q] + c));
  };
  for (const LinearSpring& s : linear_) {
    const int points[2] = {s.a, s.b};
    add_slots(points, 2, &linear_slots_);
  }
  for (const AngularSpring& s : angular_) {
    const int points[3] = {s.center, s.a, s.b};
    add_slots(points, 3, &angular_slots_);
  }
}

void SpringPipe::ApplyConstraint(const Eigen::VectorXd& m, Eigen::VectorXd* x) const {
  const int n1 = spec_.lattice_n1;
  const Matrix3 R = EndRotation(m[3], m[4]);
  const Vector3 xi(m[0], m[1], m[2]);
  const Vector3 end_center(spec_.length, 0.0, 0.0);
  for (int j = 0; j < spec_.lattice_n2; ++j) {
    for (int k = 0; k < spec_.lattice_n3; ++k) {
      const int first = PointIndex(0, j, k), last = PointIndex(n1 - 1, j, k);
      x->segment<3>(3 * first) = rest_.segment<3>(3 * first);
      x->segment<3>(3 * last) = xi + R * (rest_.segment<3>(3 * last) - end_center);
    }
  }
}

Eigen::VectorXd SpringPipe::InitialGuess(const Eigen::VectorXd& m) const {
  // Sections at equal arc length on a centreline of length L1 from the origin (tangent x1) to ξ
  // (tangent R·x1), each turned by the slerp of the identity to R, then set square to the chord
  // to the next section: each point's angular springs measure its section's edges against its
  // forward x1 edge, so a section square to the curve's tangent instead (half a segment's turn
  // off) loads them all and costs Newton some 40 iterations more from a cold start.
  const int n1 = spec_.lattice_n1;
  const Matrix3 end_rotation = EndRotation(m[3], m[4]);
  const Eigen::Quaterniond end(end_rotation);
  const internal::BentCurve curve =
      internal::MakeBentCurve(Vector3(m[0], m[1], m[2]), Vector3::UnitX(),
                              end_rotation * Vector3::UnitX(), Vector3::UnitZ(), spec_.length, n1);
  Eigen::VectorXd x(3 * num_points_);
  for (int i = 0; i < n1; ++i) {
    const double s = static_cast<double>(i) / (n1 - 1);
    const Eigen::Quaterniond turned = Eigen::Quaterniond::Identity().slerp(s, end);
    const auto here = static_cast<std::size_t>(i);
    const Vector3 axis =
        i + 1 < n1 ? Vector3(curve.points[here + 1] - curve.points[here]) : curve.tangents[here];
    const Matrix3 R = (Eigen::Quaterniond::FromTwoVectors(turned * Vector3::UnitX(), axis) * turned)
                          .toRotationMatrix();
    for (int j = 0; j < spec_.lattice_n2; ++j) {
      for (int k = 0; k < spec_.lattice_n3; ++k) {
        const int p = PointIndex(i, j, k);
        Vector3 offset = rest_.segment<3>(3 * p);
        offset.x() = 0.0;
        x.segment<3>(3 * p) = curve.points[static_cast<std::size_t>(i)] + R * offset;
      }
    }
  }
  ApplyConstraint(m, &x);
  return x;
}

double SpringPipe::Evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  double energy = 0.0;
  for (const LinearSpring& s : linear_) {
    const Vector3 d = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.a);
    const double l = d.norm();
    energy += 0.5 * k_lin_ * (l - s.rest_length) * (l - s.rest_length);
    if (gradient != nullptr) {
      const Vector3 f = k_lin_ * (l - s.rest_length) / l * d;
      gradient->segment<3>(3 * s.b) += f;
      gradient->segment<3>(3 * s.a) -= f;
    }
  }
  Eigen::Matrix<double, 6, 1> g;
  for (const AngularSpring& s : angular_) {
    const Vector3 u = x.segment<3>(3 * s.a) - x.segment<3>(3 * s.center);
    const Vector3 v = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.center);
    if (gradient == nullptr) {  // the line search's energy alone: no derivatives.
      const double c = Cosine(u, v);
      energy += 0.5 * k_ang_ * c * c;
      continue;
    }
    const double c = CosineDerivatives(u, v, &g);
    energy += 0.5 * k_ang_ * c * c;
    {
      g *= k_ang_ * c;
      gradient->segment<3>(3 * s.a) += g.head<3>();
      gradient->segment<3>(3 * s.b) += g.tail<3>();
      gradient->segment<3>(3 * s.center) -= g.head<3>() + g.tail<3>();
    }
  }
  return energy;
}

double SpringPipe::Energy(const Eigen::VectorXd& x) const { return Evaluate(x, nullptr); }

double SpringPipe::EnergyAndGradient(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) const {
  gradient->setZero(x.size());
  return Evaluate(x, gradient);
}

void SpringPipe::Hessian(const Eigen::VectorXd& x, Eigen::SparseMatrix<double>* hessian) const {
  if (hessian->rows() != pattern_.rows() || hessian->nonZeros() != pattern_.nonZeros() ||
      !hessian->isCompressed()) {
    *hessian = pattern_;
  }
  double* values = hessian->valuePtr();
  std::fill(values, values + hessian->nonZeros(), 0.0);
  const int* slot = linear_slots_.data();
  for (const LinearSpring& s : linear_) {
    const Vector3 d = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.a);
    const double l = d.norm();
    // K = k_lin·(d̂d̂ᵀ + (l - l0)/l·(I - d̂d̂ᵀ)).
    const double t = (l - s.rest_length) / l;
    Matrix3 K = (k_lin_ * (1.0 - t) / (l * l)) * (d * d.transpose());
    K.diagonal().array() += k_lin_ * t;
    // Local order (a, b): [[K, -K], [-K, K]].
    AddBlock(K, 1.0, values, slot);
    AddBlock(K, -1.0, values, slot + 3);
    AddBlock(K, -1.0, values, slot + 6);
    AddBlock(K, 1.0, values, slot + 9);
    slot += 12;
  }
  slot = angular_slots_.data();
  for (const AngularSpring& s : angular_) {
    const Vector3 u = x.segment<3>(3 * s.a) - x.segment<3>(3 * s.center);
    const Vector3 v = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.center);
    // With û = u/|u|, v̂ = v/|v| and c = û·v̂ (CosineDerivatives, written out in unit vectors):
    // ∂c/∂u = (v̂ - c·û)/|u|, ∂²c/∂u² = (3c·ûûᵀ - ûv̂ᵀ - v̂ûᵀ - c·I)/|u|²,
    // ∂²c/∂u∂v = (I - ûûᵀ - v̂v̂ᵀ + c·ûv̂ᵀ)/(|u||v|); E = k_ang·c²/2, so H = k_ang·(∇c∇cᵀ + c·∇²c).
    const double inv_a = 1.0 / u.norm(), inv_b = 1.0 / v.norm();
    const Vector3 uh = u * inv_a, vh = v * inv_b;
    const double c = uh.dot(vh);
    const Vector3 gu = (vh - c * uh) * inv_a, gv = (uh - c * vh) * inv_b;
    const Matrix3 uv = uh * vh.transpose();
    const Matrix3 sym = uv + uv.transpose();
    const Matrix3 uu = uh * uh.transpose(), vv = vh * vh.transpose();
    Matrix3 Huu = (c * inv_a * inv_a) * (3.0 * c * uu - sym) + gu * gu.transpose();
    Huu.diagonal().array() -= c * c * inv_a * inv_a;
    Matrix3 Hvv = (c * inv_b * inv_b) * (3.0 * c * vv - sym) + gv * gv.transpose();
    Hvv.diagonal().array() -= c * c * inv_b * inv_b;
    Matrix3 Huv = (c * inv_a * inv_b) * (c * uv - uu - vv) + gu * gv.transpose();
    Huv.diagonal().array() += c * inv_a * inv_b;
    Huu *= k_ang_;
    Hvv *= k_ang_;
    Huv *= k_ang_;
    // u = x_a - x_c, v = x_b - x_c: local order (center, a, b); blocks (p, q) in that order.
    const Matrix3 Hca = -(Huu + Huv.transpose()), Hcb = -(Huv + Hvv);
    const Matrix3 Hcc = Huu + Huv + Huv.transpose() + Hvv;
    const Matrix3 Huv_t = Huv.transpose(), Hca_t = Hca.transpose(), Hcb_t = Hcb.transpose();
    AddBlock(Hcc, 1.0, values, slot);
    AddBlock(Hca, 1.0, values, slot + 3);
    AddBlock(Hcb, 1.0, values, slot + 6);
    AddBlock(Hca_t, 1.0, values, slot + 9);
    AddBlock(Huu, 1.0, values, slot + 12);
    AddBlock(Huv, 1.0, values, slot + 15);
    AddBlock(Hcb_t, 1.0, values, slot + 18);
    AddBlock(Huv_t, 1.0, values, slot + 21);
    AddBlock(Hvv, 1.0, values, slot + 24);
    slot += 27;
  }
}

StrainReport SpringPipe::Strains(const Eigen::VectorXd& x) const {
  StrainReport report;
  report.stretch_limit = limits_.max_stretch;
  report.curvature_limit = limits_.max_curvature;
  for (const LinearSpring& s : linear_) {
    const double l = (x.segment<3>(3 * s.b) - x.segment<3>(3 * s.a)).norm();
    report.max_stretch = std::max(report.max_stretch, std::abs(l - s.rest_length) / s.rest_length);
  }
  for (const AngularSpring& s : angular_) {
    const Vector3 u = x.segment<3>(3 * s.a) - x.segment<3>(3 * s.center);
    const Vector3 v = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.center);
    report.max_curvature = std::max(report.max_curvature, std::abs(Cosine(u, v)));
  }
  return report;
}

Shape SpringPipe::ComputeShape(const Eigen::VectorXd& x) const {
  // Every lattice point is a sample; the mesh is the lattice's outer surface.
  const int n1 = spec_.lattice_n1, n2 = spec_.lattice_n2, n3 = spec_.lattice_n3;
  Shape shape;
  shape.vertices.reserve(static_cast<std::size_t>(num_points_));
  for (int p = 0; p < num_points_; ++p) shape.vertices.emplace_back(x.segment<3>(3 * p));
  shape.samples = shape.vertices;
  auto quad = [&shape](int a, int b, int c, int d) {
    shape.triangles.emplace_back(a, b, c);
    shape.triangles.emplace_back(a, c, d);
  };
  for (int i = 0; i + 1 < n1; ++i) {
    for (int j = 0; j + 1 < n2; ++j) {
      quad(PointIndex(i, j, 0), PointIndex(i, j + 1, 0), PointIndex(i + 1, j + 1, 0),
           PointIndex(i + 1, j, 0));
      quad(PointIndex(i, j, n3 - 1), PointIndex(i + 1, j, n3 - 1), PointIndex(i + 1, j + 1, n3 - 1),
           PointIndex(i, j + 1, n3 - 1));
    }
    for (int k = 0; k + 1 < n3; ++k) {
      quad(PointIndex(i, 0, k), PointIndex(i + 1, 0, k), PointIndex(i + 1, 0, k + 1),
           PointIndex(i, 0, k + 1));
      quad(PointIndex(i, n2 - 1, k), PointIndex(i, n2 - 1, k + 1), PointIndex(i + 1, n2 - 1, k + 1),
           PointIndex(i + 1, n2 - 1, k));
    }
  }
  for (int j = 0; j + 1 < n2; ++j) {
    for (int k = 0; k + 1 < n3; ++k) {
      quad(PointIndex(0, j, k), PointIndex(0, j, k + 1), PointIndex(0, j + 1, k + 1),
           PointIndex(0, j + 1, k));
      quad(PointIndex(n1 - 1, j, k), PointIndex(n1 - 1, j + 1, k), PointIndex(n1 - 1, j + 1, k + 1),
           PointIndex(n1 - 1, j, k + 1));
    }
  }
  shape.UpdateBounds();
  return shape;
}

GraspFrames SpringPipe::ComputeGraspFrames(const Eigen::VectorXd& m) const {
  GraspFrames frames;
  frames.X_OA2.translation() = Vector3(m[0], m[1], m[2]);
  frames.X_OA2.linear() = EndRotation(m[3], m[4]);
  return frames;
}

double SpringPipe::force_scale() const {
  // Bending stiffness E·L2·L3³/12 over the length squared.
  return spec_.youngs_modulus * spec_.width * std::pow(spec_.thickness, 3) / 12.0 /
         (spec_.length * spec_.length);
}

}  // namespace deformd::planner
