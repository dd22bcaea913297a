#include "deformd/planner/roadmap/deformation_set.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "deformd/planner/check.h"
#include "deformd/planner/roadmap/placement.h"

namespace deformd::planner {
namespace {

// A query join's step count is this many times d_d / max_step, as the library's first walks are:
// shapes do not move uniformly along the constraint line, and every step that outruns max_step
// costs Refine a cold-ish solve from a blend (on the pipe, at 1.0, a third of a warm plan's join
// time was Refine's; at 1.3 its joins took 10 % less CPU in all).
constexpr double kJoinStepsFactor = 1.3;

}  // namespace

std::uint64_t NewShapeKeyBlock() {
  static std::atomic<std::uint64_t> next_block{1};
  return next_block.fetch_add(1) << 32;
}

double LargestPointMove(const Shape& a, const Shape& b) {
  double largest_sq = 0.0;
  const std::size_t ns = std::min(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < ns; ++i) {
    largest_sq = std::max(largest_sq, (a.samples[i] - b.samples[i]).squaredNorm());
  }
  if (a.vertices.size() == b.vertices.size()) {
    for (std::size_t i = 0; i < a.vertices.size(); ++i) {
      largest_sq = std::max(largest_sq, (a.vertices[i] - b.vertices[i]).squaredNorm());
    }
  }
  return std::sqrt(largest_sq);
}

DeformationSet::DeformationSet(const DeformationLibrary& library, double max_step)
    : library_(library), max_step_(max_step), key_block_(NewShapeKeyBlock()) {
  DEFORMD_REQUIRE(max_step > 0.0, "deformation step bound must be positive");
  num_library_ = library.num_deformations();
  deformations_.reserve(num_library_ + 4);
  for (const Deformation& d : library.deformations()) {
    RoadmapDeformation r;
    r.m = d.m;
    r.x = d.x;
    r.shape = d.shape;
    r.radius = ShapeRadius(d.shape);
    r.library_id = d.id;
    r.shape_key = key_block_ | next_key_++;
    deformations_.push_back(std::move(r));
  }
  for (std::size_t e = 0; e < library.num_edges(); ++e) {
    const DeformationEdge& edge = library.edges()[e];
    DeformationPath p;
    p.a = edge.a;
    p.b = edge.b;
    p.library_edge = static_cast<std::int64_t>(e);
    p.distance = edge.distance;
    AddPath(std::move(p));
  }
}

std::uint32_t DeformationSet::AddPath(DeformationPath path) {
  const auto index = static_cast<std::uint32_t>(paths_.size());
  deformations_[path.a].paths.push_back(index);
  deformations_[path.b].paths.push_back(index);
  paths_.push_back(std::move(path));
  return index;
}

// Subdivides every step whose surface motion exceeds max_step by solving intermediate equilibria
// warm-started from the linear blend of the two states; repeats up to a few times.
bool DeformationSet::Refine(DeformationPath* path, EquilibriumSolver& solver) const {
  const ElasticModel& model = library_.model();
  for (int pass = 0; pass < 6; ++pass) {
    bool changed = false;
    std::vector<Eigen::VectorXd> ms{path->m.front()}, xs{path->x.front()};
    std::vector<Shape> shapes{path->shapes.front()};
    for (std::size_t i = 0; i + 1 < path->x.size(); ++i) {
      const double move = LargestPointMove(path->shapes[i], path->shapes[i + 1]);
      const int pieces = move > max_step_ ? static_cast<int>(std::ceil(move / max_step_)) : 1;
      for (int j = 1; j < pieces; ++j) {
        const double s = static_cast<double>(j) / pieces;
        const Eigen::VectorXd m = (1.0 - s) * path->m[i] + s * path->m[i + 1];
        const Eigen::VectorXd x0 = (1.0 - s) * path->x[i] + s * path->x[i + 1];
        EquilibriumResult r = solver.Solve(m, x0);
        if (!r.converged() || !r.stable || !r.admissible()) return false;
        ms.push_back(m);
        shapes.push_back(model.ComputeShape(r.x));
        xs.push_back(std::move(r.x));
        changed = true;
      }
      ms.push_back(path->m[i + 1]);
      xs.push_back(path->x[i + 1]);
      shapes.push_back(path->shapes[i + 1]);
    }
    path->m = std::move(ms);
    path->x = std::move(xs);
    path->shapes = std::move(shapes);
    if (!changed) return true;
  }
  for (std::size_t i = 0; i + 1 < path->shapes.size(); ++i) {
    if (LargestPointMove(path->shapes[i], path->shapes[i + 1]) > max_step_) return false;
  }
  return true;
}

bool DeformationSet::Prepare(std::uint32_t p, EquilibriumSolver& solver) {
  DeformationPath& path = paths_[p];
  if (path.prepared) return path.valid;
  path.prepared = true;
  path.valid = false;
  if (path.library_edge < 0) return WalkQueryJoin(&path, solver);
  std::vector<Eigen::VectorXd> states;
  if (!library_.EdgeStates(static_cast<std::uint32_t>(path.library_edge),
                           static_cast<DeformationId>(path.a), solver, &states) ||
      states.size() < 2) {
    return false;
  }
  const Eigen::VectorXd& ma = deformations_[path.a].m;
  const Eigen::VectorXd& mb = deformations_[path.b].m;
  const double n = static_cast<double>(states.size() - 1);
  path.m.clear();
  path.shapes.clear();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const double s = static_cast<double>(i) / n;
    path.m.push_back((1.0 - s) * ma + s * mb);
    path.shapes.push_back(i == 0                   ? deformations_[path.a].shape
                          : i + 1 == states.size() ? deformations_[path.b].shape
                                                   : model().ComputeShape(states[i]));
  }
  path.x = std::move(states);
  if (!Refine(&path, solver)) return false;
  path.keys.clear();
  path.length = 0.0;
  for (std::size_t i = 0; i < path.shapes.size(); ++i) {
    if (i == 0) {
      path.keys.push_back(deformations_[path.a].shape_key);
    } else if (i + 1 == path.shapes.size()) {
      path.keys.push_back(deformations_[path.b].shape_key);
    } else {
      path.keys.push_back(key_block_ | next_key_++);
    }
    if (i > 0) path.length += LargestPointMove(path.shapes[i - 1], path.shapes[i]);
  }
  path.valid = true;
  return true;
}

std::uint32_t DeformationSet::AddQueryDeformation(const Eigen::VectorXd& m,
                                                  const Eigen::VectorXd& x) {
  RoadmapDeformation r;
  r.m = m;
  r.x = x;
  r.shape = model().ComputeShape(x);
  r.radius = ShapeRadius(r.shape);
  r.shape_key = key_block_ | next_key_++;
  deformations_.push_back(std::move(r));
  return static_cast<std::uint32_t>(deformations_.size() - 1);
}

std::int64_t DeformationSet::AddQueryJoin(std::uint32_t q, std::uint32_t e) {
  for (std::uint32_t p : deformations_[q].paths) {
    if (Other(p, q) == e) return p;
  }
  DeformationPath path;
  path.a = q;
  path.b = e;
  path.distance = DeformationDistance(deformations_[q].shape, deformations_[e].shape);
  return AddPath(std::move(path));
}

bool DeformationSet::ConnectQueryDeformation(std::uint32_t q, std::uint32_t e,
                                             EquilibriumSolver& solver) {
  return Prepare(static_cast<std::uint32_t>(AddQueryJoin(q, e)), solver);
}

bool DeformationSet::WalkQueryJoin(DeformationPath* out, EquilibriumSolver& solver) {
  DeformationPath& path = *out;
  const RoadmapDeformation& from = deformations_[path.a];
  const RoadmapDeformation& to = deformations_[path.b];
  const double distance = path.distance;
  path.m.clear();
  path.x.clear();
  path.shapes.clear();
  path.keys.clear();
  if (distance <= 1e-12) {
    path.m = {from.m, to.m};
    path.x = {from.x, to.x};
    path.shapes = {from.shape, to.shape};
  } else {
    // Walk from the query's state to e's; when that fails (a straight, symmetric state pushed past
    // buckling stays on the unstable straight branch), walk from e's state back to the query's m
    // and accept it when it ends on the query's shape.
    ContinuationOptions options;
    options.steps =
        std::max(2, static_cast<int>(std::ceil(kJoinStepsFactor * distance / max_step_)));
    ContinuationResult walk = FollowConstraintPath(solver, from.m, from.x, to.m, options);
    if (walk.status != ContinuationResult::Status::kOk || walk.states.size() < 2 ||
        DeformationDistance(model().ComputeShape(walk.states.back()), to.shape) > max_step_) {
      walk = FollowConstraintPath(solver, to.m, to.x, from.m, options);
      if (walk.status != ContinuationResult::Status::kOk || walk.states.size() < 2) return false;
      if (DeformationDistance(model().ComputeShape(walk.states.back()), from.shape) > max_step_) {
        return false;  // another branch.
      }
      std::reverse(walk.states.begin(), walk.states.end());
    }
    const double n = static_cast<double>(walk.states.size() - 1);
    for (std::size_t i = 0; i < walk.states.size(); ++i) {
      const double s = static_cast<double>(i) / n;
      path.m.push_back((1.0 - s) * from.m + s * to.m);
      path.shapes.push_back(i == 0                        ? from.shape
                            : i + 1 == walk.states.size() ? to.shape
                                                          : model().ComputeShape(walk.states[i]));
    }
    path.x = std::move(walk.states);
    path.x.front() = from.x;
    path.x.back() = to.x;
  }
  if (!Refine(&path, solver)) return false;
  path.length = 0.0;
  for (std::size_t i = 0; i < path.shapes.size(); ++i) {
    path.keys.push_back(i == 0                        ? from.shape_key
                        : i + 1 == path.shapes.size() ? to.shape_key
                                                      : (key_block_ | next_key_++));
    if (i > 0) path.length += LargestPointMove(path.shapes[i - 1], path.shapes[i]);
  }
  path.valid = true;
  return true;
}

void DeformationSet::RestoreQueryPath(std::uint32_t a, std::uint32_t b,
                                      std::vector<Eigen::VectorXd> m,
                                      std::vector<Eigen::VectorXd> x) {
  DeformationPath path;
  path.a = a;
  path.b = b;
  path.distance = DeformationDistance(deformations_[a].shape, deformations_[b].shape);
  if (x.empty()) {  // not walked (or not walkable) when saved: walked again when an edge needs it.
    AddPath(std::move(path));
    return;
  }
  path.prepared = true;
  path.valid = true;
  path.m = std::move(m);
  path.x = std::move(x);
  for (std::size_t i = 0; i < path.x.size(); ++i) {
    path.shapes.push_back(i == 0                   ? deformations_[a].shape
                          : i + 1 == path.x.size() ? deformations_[b].shape
                                                   : model().ComputeShape(path.x[i]));
    path.keys.push_back(i == 0                   ? deformations_[a].shape_key
                        : i + 1 == path.x.size() ? deformations_[b].shape_key
                                                 : (key_block_ | next_key_++));
    if (i > 0) path.length += LargestPointMove(path.shapes[i - 1], path.shapes[i]);
  }
  AddPath(std::move(path));
}

void DeformationSet::RestoreLibraryPath(std::uint32_t p, std::vector<Eigen::VectorXd> m,
                                        std::vector<Eigen::VectorXd> x) {
  DEFORMD_REQUIRE(p < paths_.size() && paths_[p].library_edge >= 0,
                  "restored path " + std::to_string(p) + " is not a library path");
  DeformationPath& path = paths_[p];
  const RoadmapDeformation& a = deformations_[path.a];
  const RoadmapDeformation& b = deformations_[path.b];
  DEFORMD_REQUIRE(!(x.size() < 2 || m.size() != x.size() || x.front().size() != a.x.size() ||
                    x.back().size() != b.x.size() || m.front() != a.m || m.back() != b.m),
                  "restored path " + std::to_string(p) + " does not run between its deformations");
  path.m = std::move(m);
  path.x = std::move(x);
  path.x.front() = a.x;
  path.x.back() = b.x;
  path.shapes.clear();
  path.keys.clear();
  path.length = 0.0;
  for (std::size_t i = 0; i < path.x.size(); ++i) {
    path.shapes.push_back(i == 0                   ? a.shape
                          : i + 1 == path.x.size() ? b.shape
                                                   : model().ComputeShape(path.x[i]));
    path.keys.push_back(i == 0                   ? a.shape_key
                        : i + 1 == path.x.size() ? b.shape_key
                                                 : (key_block_ | next_key_++));
    if (i > 0) path.length += LargestPointMove(path.shapes[i - 1], path.shapes[i]);
  }
  path.prepared = true;
  path.valid = true;
}

std::vector<std::uint32_t> DeformationSet::NearestLibraryByConstraint(const Eigen::VectorXd& m,
                                                                      std::size_t count) const {
  const auto& params = model().constraint_parameters();
  Eigen::VectorXd scale(m.size());
  for (int i = 0; i < m.size(); ++i) {
    const double range = params[i].max - params[i].min;
    scale[i] = range > 0.0 ? 1.0 / range : 1.0;
  }
  std::vector<std::pair<double, std::uint32_t>> order;
  order.reserve(num_library_);
  for (std::uint32_t i = 0; i < num_library_; ++i) {
    order.emplace_back((deformations_[i].m - m).cwiseProduct(scale).squaredNorm(), i);
  }
  count = std::min(count, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count), order.end());
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < count; ++i) out.push_back(order[i].second);
  return out;
}

namespace {

constexpr std::size_t kBlock = 16;  // estimated allocator overhead of one heap block.

std::size_t VectorBytes(const Eigen::VectorXd& v) {
  return static_cast<std::size_t>(v.size()) * sizeof(double) + (v.size() > 0 ? kBlock : 0);
}

std::size_t ShapeBytes(const Shape& s) {
  return (s.samples.capacity() + s.vertices.capacity()) * sizeof(Eigen::Vector3d) +
         s.triangles.capacity() * sizeof(Eigen::Vector3i) +
         s.block_bounds.capacity() * sizeof(Box3) + 4 * kBlock;
}

}  // namespace

void DeformationSet::DropWalkedStates() {
  for (DeformationPath& p : paths_) {
    if (!p.prepared) continue;
    if (p.valid) p.prepared = false;
    p.m = {};
    p.x = {};
    p.shapes = {};
    p.keys = {};
  }
}

std::size_t DeformationSet::MemoryBytes() const {
  std::size_t bytes = deformations_.capacity() * sizeof(RoadmapDeformation);
  for (const RoadmapDeformation& d : deformations_) {
    bytes += VectorBytes(d.m) + VectorBytes(d.x) + ShapeBytes(d.shape) +
             d.paths.capacity() * sizeof(std::uint32_t) + kBlock;
  }
  bytes += paths_.capacity() * sizeof(DeformationPath);
  for (const DeformationPath& p : paths_) {
    for (const auto& m : p.m) bytes += VectorBytes(m);
    for (const auto& x : p.x) bytes += VectorBytes(x);
    for (const Shape& s : p.shapes) bytes += ShapeBytes(s);
    bytes += (p.m.capacity() + p.x.capacity()) * sizeof(Eigen::VectorXd) +
             p.shapes.capacity() * sizeof(Shape) + p.keys.capacity() * sizeof(std::uint64_t);
  }
  return bytes;
}

}  // namespace deformd::planner
