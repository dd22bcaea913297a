// A CollisionChecker made of axis-aligned boxes, for the planner's unit tests: a shape collides
// when one of its triangles overlaps a box (separating-axis test, Akenine-Möller 2001) or one of
// its samples lies in a box.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "deformd/planner/world.h"

namespace deformd::planner::testing {

inline bool TriangleOverlapsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c, const Box3& box) {
  const Eigen::Vector3d center = box.center();
  const Eigen::Vector3d half = 0.5 * box.sizes();
  const std::array<Eigen::Vector3d, 3> v{a - center, b - center, c - center};
  const std::array<Eigen::Vector3d, 3> e{v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Eigen::Vector3d& axis) {
    if (axis.squaredNorm() < 1e-30) return false;
    const double p0 = v[0].dot(axis), p1 = v[1].dot(axis), p2 = v[2].dot(axis);
    const double r = half.x() * std::abs(axis.x()) + half.y() * std::abs(axis.y()) +
                     half.z() * std::abs(axis.z());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (int i = 0; i < 3; ++i) {
    if (separated(Eigen::Vector3d::Unit(i))) return false;
    for (int j = 0; j < 3; ++j) {
      if (separated(Eigen::Vector3d::Unit(i).cross(e[j]))) return false;
    }
  }
  return !separated(e[0].cross(e[1]));
}

class BoxWorld final : public CollisionChecker {
 public:
  BoxWorld(std::vector<Box3> boxes, double resolution, std::uint64_t version = 1)
      : boxes_(std::move(boxes)), resolution_(resolution), version_(version) {}

  bool InCollision(std::uint64_t, const Shape& shape, const Pose& X_WO) const override {
    Box3 bounds;
    std::vector<Eigen::Vector3d> p(shape.vertices.size());
    for (std::size_t i = 0; i < p.size(); ++i) bounds.extend(p[i] = X_WO * shape.vertices[i]);
    for (const auto& s : shape.samples) bounds.extend(X_WO * s);
    for (const Box3& box : boxes_) {
      if (!box.intersects(bounds)) continue;
      for (const auto& s : shape.samples) {
        if (box.contains(X_WO * s)) return true;
      }
      for (const auto& t : shape.triangles) {
        Box3 tb(p[t[0]]);
        tb.extend(p[t[1]]);
        tb.extend(p[t[2]]);
        if (!tb.intersects(box)) continue;
        if (TriangleOverlapsBox(p[t[0]], p[t[1]], p[t[2]], box)) return true;
      }
    }
    return false;
  }
  double resolution() const override { return resolution_; }
  std::uint64_t version() const override { return version_; }

  const std::vector<Box3>& boxes() const { return boxes_; }
  // A new world with `box` added (version + 1) and the changed region between the two (filled).
  BoxWorld With(const Box3& box, ChangedRegion* change) const {
    std::vector<Box3> boxes = boxes_;
    boxes.push_back(box);
    BoxWorld next(boxes, resolution_, version_ + 1);
    *change = ChangedRegion{version_, version_ + 1, {box}, {box}, {}, true};
    return next;
  }
  // A new world without box `i` (version + 1) and the changed region (freed).
  BoxWorld Without(std::size_t i, ChangedRegion* change) const {
    std::vector<Box3> boxes = boxes_;
    const Box3 removed = boxes[i];
    boxes.erase(boxes.begin() + static_cast<std::ptrdiff_t>(i));
    BoxWorld next(boxes, resolution_, version_ + 1);
    *change = ChangedRegion{version_, version_ + 1, {removed}, {}, {removed}, true};
    return next;
  }

 private:
  std::vector<Box3> boxes_;
  double resolution_;
  std::uint64_t version_;
};

}  // namespace deformd::planner::testing
