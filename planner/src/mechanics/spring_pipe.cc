#include "deformd/planner/mechanics/spring_pipe.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace deformd::planner {
namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

// Rotation of the end face: tangent (cos θ cos φ, cos θ sin φ, sin θ), no twist.
Matrix3 EndRotation(double theta, double phi) {
  return (Eigen::AngleAxisd(phi, Vector3::UnitZ()) * Eigen::AngleAxisd(-theta, Vector3::UnitY()))
      .toRotationMatrix();
}

// cos of the angle between u and v, its gradient (6) and Hessian (6×6) in (u, v).
double CosineDerivatives(const Vector3& u, const Vector3& v, Eigen::Matrix<double, 6, 1>* g,
                         Eigen::Matrix<double, 6, 6>* h) {
  const double A = u.norm(), B = v.norm();
  const double c = u.dot(v) / (A * B);
  const Vector3 gu = v / (A * B) - c * u / (A * A);
  const Vector3 gv = u / (A * B) - c * v / (B * B);
  g->head<3>() = gu;
  g->tail<3>() = gv;
  if (h != nullptr) {
    const Matrix3 I = Matrix3::Identity();
    h->topLeftCorner<3, 3>() = -(v * u.transpose() + u * v.transpose()) / (A * A * A * B) +
                               3.0 * c * u * u.transpose() / (A * A * A * A) - c * I / (A * A);
    h->bottomRightCorner<3, 3>() = -(u * v.transpose() + v * u.transpose()) / (B * B * B * A) +
                                   3.0 * c * v * v.transpose() / (B * B * B * B) - c * I / (B * B);
    const Matrix3 huv = I / (A * B) - v * v.transpose() / (A * B * B * B) -
                        u * u.transpose() / (A * A * A * B) + c * u * v.transpose() / (A * A * B * B);
    h->topRightCorner<3, 3>() = huv;
    h->bottomLeftCorner<3, 3>() = huv.transpose();
  }
  return c;
}

}  // namespace

SpringPipe::SpringPipe(const ObjectSpec& spec) : spec_(spec) {
  if (spec.type != ModelType::kSpringPipe) {
    throw std::invalid_argument("type must be spring_pipe for a SpringPipe, got " +
                                std::string(ModelTypeName(spec.type)));
  }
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
          for (int c = 0; c < 3; ++c) triplets.emplace_back(3 * points[p] + r, 3 * points[q] + c, 0.0);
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
  auto add_slots = [&](const int* points, int count, std::vector<int>* slots) {
    for (int p = 0; p < count; ++p)
      for (int q = 0; q < count; ++q)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) slots->push_back(slot(3 * points[p] + r, 3 * points[q] + c));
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
  // Sections along a cubic Hermite centreline from the origin (tangent x1) to ξ (tangent R·x1),
  // each turned by the slerp of the identity to R: a smooth bend close to the equilibrium.
  const int n1 = spec_.lattice_n1;
  const double L1 = spec_.length;
  const Eigen::Quaterniond end(EndRotation(m[3], m[4]));
  const Vector3 xi(m[0], m[1], m[2]);
  const Vector3 t0 = L1 * Vector3::UnitX(), t1 = L1 * (end * Vector3::UnitX());
  Eigen::VectorXd x(3 * num_points_);
  for (int i = 0; i < n1; ++i) {
    const double s = static_cast<double>(i) / (n1 - 1);
    const double h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s,
                 h11 = s * s * s - s * s;
    const Vector3 center = h10 * t0 + h01 * xi + h11 * t1;
    const Matrix3 R = Eigen::Quaterniond::Identity().slerp(s, end).toRotationMatrix();
    for (int j = 0; j < spec_.lattice_n2; ++j) {
      for (int k = 0; k < spec_.lattice_n3; ++k) {
        const int p = PointIndex(i, j, k);
        Vector3 offset = rest_.segment<3>(3 * p);
        offset.x() = 0.0;
        x.segment<3>(3 * p) = center + R * offset;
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
    const double c = CosineDerivatives(u, v, &g, nullptr);
    energy += 0.5 * k_ang_ * c * c;
    if (gradient != nullptr) {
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
  const Matrix3 I = Matrix3::Identity();
  const int* slot = linear_slots_.data();
  for (const LinearSpring& s : linear_) {
    const Vector3 d = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.a);
    const double l = d.norm();
    const Matrix3 dd = d * d.transpose() / (l * l);
    const Matrix3 K = k_lin_ * (dd + (l - s.rest_length) / l * (I - dd));
    // Local order (a, b): [[K, -K], [-K, K]].
    for (int p = 0; p < 2; ++p)
      for (int q = 0; q < 2; ++q) {
        const double sign = p == q ? 1.0 : -1.0;
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) values[*slot++] += sign * K(r, c);
      }
  }
  Eigen::Matrix<double, 6, 1> g;
  Eigen::Matrix<double, 6, 6> h;
  Eigen::Matrix<double, 9, 9> local;
  Eigen::Matrix<double, 6, 9> T = Eigen::Matrix<double, 6, 9>::Zero();
  T.block<3, 3>(0, 0) = -I;
  T.block<3, 3>(0, 3) = I;
  T.block<3, 3>(3, 0) = -I;
  T.block<3, 3>(3, 6) = I;
  slot = angular_slots_.data();
  for (const AngularSpring& s : angular_) {
    const Vector3 u = x.segment<3>(3 * s.a) - x.segment<3>(3 * s.center);
    const Vector3 v = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.center);
    const double c = CosineDerivatives(u, v, &g, &h);
    const Eigen::Matrix<double, 6, 6> huv = k_ang_ * (g * g.transpose() + c * h);
    local.noalias() = T.transpose() * huv * T;  // local order (center, a, b).
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q)
        for (int r = 0; r < 3; ++r)
          for (int cc = 0; cc < 3; ++cc) values[*slot++] += local(3 * p + r, 3 * q + cc);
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
  Eigen::Matrix<double, 6, 1> g;
  for (const AngularSpring& s : angular_) {
    const Vector3 u = x.segment<3>(3 * s.a) - x.segment<3>(3 * s.center);
    const Vector3 v = x.segment<3>(3 * s.b) - x.segment<3>(3 * s.center);
    report.max_curvature = std::max(report.max_curvature, std::abs(CosineDerivatives(u, v, &g, nullptr)));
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
      quad(PointIndex(i, j, 0), PointIndex(i, j + 1, 0), PointIndex(i + 1, j + 1, 0), PointIndex(i + 1, j, 0));
      quad(PointIndex(i, j, n3 - 1), PointIndex(i + 1, j, n3 - 1), PointIndex(i + 1, j + 1, n3 - 1),
           PointIndex(i, j + 1, n3 - 1));
    }
    for (int k = 0; k + 1 < n3; ++k) {
      quad(PointIndex(i, 0, k), PointIndex(i + 1, 0, k), PointIndex(i + 1, 0, k + 1), PointIndex(i, 0, k + 1));
      quad(PointIndex(i, n2 - 1, k), PointIndex(i, n2 - 1, k + 1), PointIndex(i + 1, n2 - 1, k + 1),
           PointIndex(i + 1, n2 - 1, k));
    }
  }
  for (int j = 0; j + 1 < n2; ++j) {
    for (int k = 0; k + 1 < n3; ++k) {
      quad(PointIndex(0, j, k), PointIndex(0, j, k + 1), PointIndex(0, j + 1, k + 1), PointIndex(0, j + 1, k));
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
