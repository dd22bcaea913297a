// What the planner needs to know about the world, as interfaces that perception/ implements.
// A unit test of the planner can implement them with a handful of boxes.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

struct ChangedRegion;

// Answers "is this shape, placed at X_WO, in collision with the world?" for one immutable world
// snapshot. Implementations are safe to call from several planner threads at once.
class CollisionChecker {
 public:
  virtual ~CollisionChecker() = default;

  // `shape_key` identifies `shape` for the implementation's per-shape cache (a BVH built on first
  // use): equal keys must mean equal shapes for the lifetime of the process. `shape` is in frame O.
  // @returns true when any part of the shape at X_WO overlaps an occupied voxel or a static
  // obstacle.
  virtual bool InCollision(std::uint64_t shape_key, const Shape& shape, const Pose& X_WO) const = 0;

  // InCollision, and when it returns true a witness: *witness (in W) is a box of the world that
  // the shape meets and that is occupied throughout, so the shape at X_WO stays in collision while
  // no part of the box is freed (a map change re-opens a blocked roadmap item only when it frees
  // part of its witness). An empty box when the implementation cannot name one, as this default.
  // @pre witness != nullptr.
  virtual bool FindCollision(std::uint64_t shape_key, const Shape& shape, const Pose& X_WO,
                             Box3* witness) const {
    witness->setEmpty();
    return InCollision(shape_key, shape, X_WO);
  }

  // A checker over part of this world that holds everything `region` (a change that led to this
  // world) filled: each voxel and static obstacle of this world that the world before the change
  // lacked, perhaps with others of this world, answered as this checker answers them (same test,
  // same witnesses). A shape that was free before the change collides in this world exactly when
  // it collides in the part, so a roadmap can resolve its free items against the few filled
  // voxels instead of the whole map. nullptr (this default) when the implementation names no such
  // part: this checker itself is one.
  virtual std::unique_ptr<CollisionChecker> FilledPart(const ChangedRegion& region) const {
    (void)region;
    return nullptr;
  }

  // The size (m) of the smallest feature the world resolves: the map's leaf size.
  virtual double resolution() const = 0;

  // Monotonically increasing version of the world this checker answers for.
  virtual std::uint64_t version() const = 0;
};

// The part of the world whose occupancy changed between two snapshots, as axis-aligned boxes in W.
// `filled` and `freed` say which way it changed: a roadmap then re-checks only what was free and
// is touched by a filled box, and what was blocked and is touched by a freed box.
struct ChangedRegion {
  std::uint64_t from_version = 0;
  std::uint64_t to_version = 0;
  std::vector<Box3> boxes;   // in W, every change; empty when nothing changed.
  std::vector<Box3> filled;  // in W, the part of `boxes` that became occupied.
  std::vector<Box3> freed;   // in W, the part of `boxes` that became free.
  // True when filled and freed describe `boxes` (their union); false for a region that gives
  // `boxes` alone, each of which may then have gone either way.
  bool sided = false;
};

}  // namespace deformd::planner
