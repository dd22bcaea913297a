// What the planner needs to know about the world, as interfaces that perception/ implements.
// A unit test of the planner can implement them with a handful of boxes.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "deformd/planner/geometry.h"

namespace deformd::planner {

struct ChangedRegion;

// What lies nearest a placed shape: the least distance between the shape's surface (its
// triangles) and the world's obstacles as the map has them, before any dilation.
struct ObstacleProximity {
  enum class Kind {
    kNone,      // nothing within the distance searched.
    kOccupied,  // an occupied voxel of the map.
    kUnknown,   // a voxel the map does not know (never observed, or outside its bounds), counted
                // as an obstacle.
    kStatic,    // a static obstacle (box or mesh).
  };
  Kind kind = Kind::kNone;
  // m, >= 0: 0 when the shape meets the obstacle; +inf with kNone.
  double distance = std::numeric_limits<double>::infinity();
  // In W: the centre of the nearest voxel, or the nearest point of a static obstacle.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
};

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

  // Measures how near the shape at X_WO comes to the world's obstacles (occupied voxels, unknown
  // voxels when the world counts them as obstacles, static obstacles), exactly and before the
  // dilation by clearance that InCollision answers with; searches up to `max_distance` (m) and
  // reports kNone beyond it. @returns false (this default) when the implementation cannot
  // measure. @pre out != nullptr.
  virtual bool MeasureProximity(std::uint64_t shape_key, const Shape& shape, const Pose& X_WO,
                                double max_distance, ObstacleProximity* out) const {
    (void)shape_key, (void)shape, (void)X_WO, (void)max_distance;
    *out = ObstacleProximity();
    return false;
  }

  // The least distance (m) to anything occupied that a shape InCollision calls free keeps, at
  // every configuration of a motion whose surface points move at most `motion_step()` between
  // two checks. 0 (this default): the checker answers contact only.
  virtual double clearance() const { return 0.0; }
  // m: the largest surface move between two checks that clearance() holds for; 0 = any.
  virtual double motion_step() const { return 0.0; }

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
