// The local planner of §4.3 (DESIGN.md §5): the rigid motion at the start deformation, then the
// deformation path at the goal placement, checked coarse to fine at a step that bounds every
// surface move between two checks; the cells each check sweeps; and the cache of the deformation
// halves, which every edge into one node through one path shares. Internal to the roadmap.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <unordered_map>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/roadmap/cell_index.h"
#include "deformd/planner/roadmap/deformation_set.h"
#include "deformd/planner/world.h"

namespace deformd::planner {

// Where one configuration is, as a check finds it.
enum class Placement : std::uint8_t {
  kFree,
  kCollides,
  kOutside,  // a surface point leaves the workspace: the map cannot change that.
};

// What one configuration's check found.
struct Contact {
  Placement placed = Placement::kFree;
  Box3 witness;  // kCollides: the checker's witness (empty: it named none).
};

// One configuration of a local motion: a shape (its checker cache key) at a placement in W.
struct MotionConfig {
  std::uint64_t key = 0;
  const Shape* shape = nullptr;
  Pose X_WO = Pose::Identity();
};

// A local motion (a view: what it names must outlive it): the rigid motion at deformation
// `from_deformation` from X_from through `via` to X_to, then deformation path `path` (-1: none)
// at X_to.
struct LocalMotion {
  std::uint32_t from_deformation;
  const Pose& X_from;
  const std::vector<Pose>& via;
  const Pose& X_to;
  std::int64_t path;
};

// One lazy check of a roadmap edge's motion.
struct MotionQuery {
  static constexpr std::uint32_t kNoHit = std::numeric_limits<std::uint32_t>::max();
  // The node at X_to, whose deformation half (path, to_node) is checked once per map version.
  std::uint32_t to_node = 0;
  bool to_checked = false;  // the node at X_to is known free: its configuration is not checked.
  // Configurations of the coarse-to-fine order to check at most, and how many are known free.
  std::size_t limit = std::numeric_limits<std::size_t>::max();
  std::uint32_t verified = 0;
  std::uint32_t hit = kNoHit;  // the configuration that collided last time: checked first.
};

enum class MotionVerdict : std::uint8_t {
  kFree,
  kBlocked,
  kPending,  // the first `limit` configurations of the order are free; more remain.
};

struct MotionCheck {
  MotionVerdict verdict = MotionVerdict::kFree;
  std::uint32_t verified = 0;               // kPending: configurations of the order known free.
  std::uint32_t hit = MotionQuery::kNoHit;  // kBlocked by a collision: the configuration.
  bool broken = false;  // kBlocked whatever the map (workspace, or a path that cannot be walked).
  // kFree: the cells the motion sweeps; kBlocked by a collision: the colliding configuration's.
  std::vector<CellKey> cells;
  Box3 witness;  // kBlocked by a collision: the checker's witness (empty: none).
};

class LocalPlanner {
 public:
  // Checks within `workspace` at a step of `check_step` (m) for the shapes and paths of
  // `deformations` (walked with `solver` when first needed), and cells of `cells` over `domain`.
  // @pre all of them outlive the local planner; check_step > 0.
  LocalPlanner(const Box3& workspace, double check_step, DeformationSet& deformations,
               EquilibriumSolver& solver, const CellIndex& cells, const Box3& domain);
  ~LocalPlanner();

  double check_step() const { return check_step_; }

  // Collision checks made (the work budget's count) and checker calls made (those inside the
  // workspace), since construction.
  struct Counts {
    std::size_t checks = 0, map_checks = 0;
  };
  Counts counts() const { return counts_; }
  // Puts the counts back to `counts` (a check that must not count, as CheckFromScratch).
  void RestoreCounts(Counts counts) { counts_ = counts; }
  // Counts one check that did not reach the checker (a lazy placement counted as checked).
  void CountCheck() { ++counts_.checks; }

  // Every surface point and mesh vertex of `shape` at X_WO inside the workspace (no map).
  bool InsideWorkspace(const Shape& shape, const Pose& X_WO) const;
  // One collision check, counted unless `prepaid`.
  Contact Check(std::uint64_t key, const Shape& shape, const Pose& X_WO,
                const CollisionChecker& checker, bool prepaid = false);

  // The cells of `shape` at X_WO, each triangle's box grown by a check step.
  std::vector<CellKey> CellsOf(const Shape& shape, const Pose& X_WO);
  // The cells to record for an item blocked by `shape` at X_WO colliding with `witness`: those
  // of the witness box near the shape (the item re-opens only when that box is freed), else,
  // without a witness, those of the whole configuration.
  std::vector<CellKey> BlockedCells(const Shape& shape, const Pose& X_WO, const Box3& witness);
  // The cells swept by many configurations: StartSweep, Sweep each, TakeSweep.
  void StartSweep();
  void Sweep(const Shape& shape, const Pose& X_WO);
  std::vector<CellKey> TakeSweep();

  // §4.3 local planner, lazily: the configurations of `motion` in coarse-to-fine order (rigid
  // part first, midpoints first) from query.verified up to query.limit, the last one (the node
  // at X_to's own) skipped when query.to_checked, and the deformation half from the cache when
  // this map version already checked it.
  MotionCheck CheckMotion(const LocalMotion& motion, const MotionQuery& query,
                          const CollisionChecker& checker);
  // The configurations of `motion` in the order it meets them, nullptr when its deformation path
  // is not at hand (not walked in this process, or not walkable). Valid until the next call.
  const std::vector<MotionConfig>* Configurations(const LocalMotion& motion);
  // The one configuration of a node: `shape` (its cache key `key`) at X_WO. Valid as above.
  const std::vector<MotionConfig>& Configuration(std::uint64_t key, const Shape& shape,
                                                 const Pose& X_WO);

  // Drops the checks of deformation halves (they hold for one map version, and name nodes).
  void ForgetHalfChecks() { half_checks_.clear(); }
  // Bytes the cache of deformation halves holds (allocator overhead estimated).
  std::size_t MemoryBytes() const;

 private:
  void AppendCells(const Shape& shape, const Pose& X_WO, CellCollector* cells) const;
  // The rigid part from X_from through `via` to X_to at deformation d: the placements, X_from
  // excluded, that bound the surface move between two checks by check_step_.
  void AppendRigidMotion(const RoadmapDeformation& d, const Pose& X_from,
                         const std::vector<Pose>& via, const Pose& X_to);
  // The deformation part at X_to: the path's shapes after the one at `from_deformation`
  // (whichever end of `path` that is), in the order the motion meets them.
  void AppendDeformationMotion(const DeformationPath& path, std::uint32_t from_deformation,
                               const Pose& X_to);
  // Appends to motion_order_ the coarse-to-fine order of motion_[lo, lo + count).
  void AppendOrder(std::size_t lo, std::size_t count);

  // The check of a deformation half by (path << 32 | node), for the current map version.
  struct HalfCheck {
    bool free = false;
    bool broken = false;         // it leaves the workspace.
    std::uint32_t hit = 0;       // the colliding configuration, counted from the half's start.
    std::vector<CellKey> cells;  // swept (free) or the colliding configuration's (blocked).
    Box3 witness;                // of the collision (blocked).
  };

  Box3 workspace_;
  double check_step_;
  DeformationSet& deformations_;
  EquilibriumSolver& solver_;
  const CellIndex& cells_;
  std::unique_ptr<CellCollector> swept_, hit_;  // a motion's cells, one configuration's.
  std::vector<MotionConfig> motion_;            // scratch: the motion being checked.
  std::vector<std::size_t> motion_order_;       // scratch: its coarse-to-fine order.
  std::unordered_map<std::uint64_t, HalfCheck> half_checks_;
  Counts counts_;
};

}  // namespace deformd::planner
