// The local planner of §4.3: rigid motion, then deformation path, checked lazily coarse to fine.
#include "local_planner.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "deformd/planner/roadmap/placement.h"
#include "grown_boxes.h"

namespace deformd::planner {
namespace {

constexpr std::size_t kBlock = 16;  // estimated allocator overhead of one heap block.

}  // namespace

LocalPlanner::LocalPlanner(const Box3& workspace, double check_step, DeformationSet& deformations,
                           EquilibriumSolver& solver, const CellIndex& cells, const Box3& domain)
    : workspace_(workspace),
      check_step_(check_step),
      deformations_(deformations),
      solver_(solver),
      cells_(cells),
      swept_(std::make_unique<CellCollector>(cells, domain)),
      hit_(std::make_unique<CellCollector>(cells, domain)) {}

LocalPlanner::~LocalPlanner() = default;

bool LocalPlanner::InsideWorkspace(const Shape& shape, const Pose& X_WO) const {
  for (const auto& p : shape.vertices) {
    if (!workspace_.contains(X_WO * p)) return false;
  }
  if (!SamplesAreVertices(shape)) {
    for (const auto& p : shape.samples) {
      if (!workspace_.contains(X_WO * p)) return false;
    }
  }
  return true;
}

Contact LocalPlanner::Check(std::uint64_t key, const Shape& shape, const Pose& X_WO,
                            const CollisionChecker& checker, bool prepaid) {
  if (!prepaid) ++counts_.checks;
  Contact contact;
  if (!InsideWorkspace(shape, X_WO)) {
    contact.placed = Placement::kOutside;
    return contact;
  }
  ++counts_.map_checks;
  if (checker.FindCollision(key, shape, X_WO, &contact.witness)) {
    contact.placed = Placement::kCollides;
  } else {
    contact.witness = Box3();
  }
  return contact;
}

// The cells every triangle (and every sample that is not a mesh vertex) touches, each grown by one
// check step so that the cells also cover the motion between two checks.
void LocalPlanner::AppendCells(const Shape& shape, const Pose& X_WO, CellCollector* cells) const {
  internal::VisitGrownBoxes(shape, X_WO, check_step_, [cells](const Box3& box) {
    cells->Add(box);
    return false;
  });
}

std::vector<CellKey> LocalPlanner::CellsOf(const Shape& shape, const Pose& X_WO) {
  hit_->Discard();
  AppendCells(shape, X_WO, hit_.get());
  return hit_->Take();
}

// The witness's cells where it can meet the shape: a witness (an obstacle's box, a large pruned
// voxel) may be far larger than the shape, and only the part that meets the shape's bounds can
// free it.
std::vector<CellKey> LocalPlanner::BlockedCells(const Shape& shape, const Pose& X_WO,
                                                const Box3& witness) {
  if (witness.isEmpty() || shape.bounds.isEmpty()) return CellsOf(shape, X_WO);
  const Eigen::Vector3d centre = X_WO * shape.bounds.center();
  const Eigen::Vector3d half = X_WO.linear().cwiseAbs() * (shape.bounds.sizes() / 2) +
                               Eigen::Vector3d::Constant(check_step_ + cells_.cell_size());
  const Box3 near = witness.intersection(Box3(centre - half, centre + half));
  if (near.isEmpty()) return CellsOf(shape, X_WO);
  std::vector<CellKey> cells;
  cells_.CellsOfBox(near, &cells);
  return cells;
}

void LocalPlanner::StartSweep() { swept_->Discard(); }

void LocalPlanner::Sweep(const Shape& shape, const Pose& X_WO) {
  AppendCells(shape, X_WO, swept_.get());
}

std::vector<CellKey> LocalPlanner::TakeSweep() { return swept_->Take(); }

void LocalPlanner::AppendRigidMotion(const RoadmapDeformation& d, const Pose& X_from,
                                     const std::vector<Pose>& via, const Pose& X_to) {
  Pose X0 = X_from;
  for (std::size_t leg = 0; leg <= via.size(); ++leg) {
    const Pose& X1 = leg < via.size() ? via[leg] : X_to;
    const double bound = RigidMotionBound(X0, X1, d.radius);
    const int steps = std::max(1, static_cast<int>(std::ceil(bound / check_step_)));
    for (int i = 1; i <= steps; ++i) {
      motion_.push_back(
          {d.shape_key, &d.shape, InterpolatePlacement(X0, X1, static_cast<double>(i) / steps)});
    }
    X0 = X1;
  }
}

void LocalPlanner::AppendDeformationMotion(const DeformationPath& path,
                                           std::uint32_t from_deformation, const Pose& X_to) {
  const bool forward = path.a == from_deformation;
  const std::size_t n = path.shapes.size();
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t i = forward ? k : n - 1 - k;
    motion_.push_back({path.keys[i], &path.shapes[i], X_to});
  }
}

// Coarse to fine: the midpoint of every interval not yet checked, breadth first.
void LocalPlanner::AppendOrder(std::size_t lo, std::size_t count) {
  if (count == 0) return;
  std::vector<std::pair<std::size_t, std::size_t>> intervals{{lo, lo + count - 1}};
  for (std::size_t head = 0; head < intervals.size(); ++head) {
    const auto [a, b] = intervals[head];
    const std::size_t mid = a + (b - a) / 2;
    motion_order_.push_back(mid);
    if (mid > a) intervals.emplace_back(a, mid - 1);
    if (mid < b) intervals.emplace_back(mid + 1, b);
  }
}

// Over 80 lines: one lazy pass whose check order, progress and hint run through both halves.
MotionCheck LocalPlanner::CheckMotion(const LocalMotion& motion, const MotionQuery& query,
                                      const CollisionChecker& checker) {
  MotionCheck out;
  out.verified = query.verified;
  out.hit = query.hit;
  const RoadmapDeformation& d = deformations_.at(motion.from_deformation);
  motion_.clear();
  // §4.3 local planner: first the rigid motion at the start deformation, ...
  AppendRigidMotion(d, motion.X_from, motion.via, motion.X_to);
  // The rigid part is ordered first, so a motion blocked there never walks its deformation path.
  motion_order_.clear();
  // The configuration that blocked this motion before (a map change re-opened it): when it still
  // collides the motion is blocked again for one check.
  const std::uint32_t hint = query.hit;
  auto blocked = [&](const MotionConfig& c, const Contact& contact) {
    out.verdict = MotionVerdict::kBlocked;
    out.cells = BlockedCells(*c.shape, c.X_WO, contact.witness);
    out.witness = contact.witness;
  };
  auto check_hint = [&]() -> std::optional<Contact> {
    if (hint >= motion_.size() || out.verified > 0) return std::nullopt;
    const Contact contact =
        Check(motion_[hint].key, *motion_[hint].shape, motion_[hint].X_WO, checker);
    if (contact.placed != Placement::kCollides) return std::nullopt;
    return contact;
  };
  // Checks the order up to its end; false when all of it is free (out is then as it was).
  auto check = [&]() -> bool {
    for (std::size_t k = out.verified; k < motion_order_.size(); ++k) {
      if (k >= query.limit) {
        out.verified = static_cast<std::uint32_t>(k);
        out.verdict = MotionVerdict::kPending;
        return true;
      }
      const MotionConfig& c = motion_[motion_order_[k]];
      const Contact contact = Check(c.key, *c.shape, c.X_WO, checker);
      if (contact.placed == Placement::kFree) continue;
      if (contact.placed == Placement::kOutside) {
        out.broken = true;  // the workspace does not change: this motion never becomes free.
        out.verdict = MotionVerdict::kBlocked;
      } else {
        blocked(c, contact);
        out.hit = static_cast<std::uint32_t>(motion_order_[k]);
      }
      return true;
    }
    // Resumed past this part (its rigid half verified by an earlier level): keep that progress.
    out.verified = std::max(out.verified, static_cast<std::uint32_t>(motion_order_.size()));
    return false;
  };
  const std::size_t rigid = motion_.size();
  if (hint < rigid) {
    if (const std::optional<Contact> contact = check_hint()) {
      blocked(motion_[hint], *contact);
      return out;
    }
  }
  AppendOrder(0, rigid - (motion.path < 0 && query.to_checked ? 1 : 0));
  if (check()) return out;
  auto sweep = [&](std::size_t from, std::size_t to) {
    swept_->Discard();
    for (std::size_t i = from; i < to; ++i) {
      AppendCells(*motion_[i].shape, motion_[i].X_WO, swept_.get());
    }
    return swept_->Take();
  };
  if (motion.path < 0) {
    out.verdict = MotionVerdict::kFree;
    out.cells = sweep(0, motion_.size());
    return out;
  }
  // ... then the deformation path at the goal placement.
  const auto p = static_cast<std::uint32_t>(motion.path);
  if (!deformations_.Prepare(p, solver_)) {
    out.broken = true;
    out.verdict = MotionVerdict::kBlocked;
    return out;
  }
  const DeformationPath& dp = deformations_.path(p);
  const std::uint64_t half_key = (static_cast<std::uint64_t>(p) << 32) | query.to_node;
  if (const auto known = half_checks_.find(half_key); known != half_checks_.end()) {
    const HalfCheck& half = known->second;
    if (!half.free) {
      out.verdict = MotionVerdict::kBlocked;
      out.broken = half.broken;
      if (!half.broken) out.hit = static_cast<std::uint32_t>(rigid) + half.hit;
      out.cells = half.cells;
      out.witness = half.witness;
      return out;
    }
    out.verdict = MotionVerdict::kFree;
    out.cells = sweep(0, rigid);
    out.cells.insert(out.cells.end(), half.cells.begin(), half.cells.end());
    return out;
  }
  AppendDeformationMotion(dp, motion.from_deformation, motion.X_to);
  if (hint >= rigid) {
    if (const std::optional<Contact> contact = check_hint()) {
      blocked(motion_[hint], *contact);
      return out;
    }
  }
  AppendOrder(rigid, motion_.size() - rigid - (query.to_checked && motion_.size() > rigid ? 1 : 0));
  if (check()) {
    if (out.verdict == MotionVerdict::kBlocked) {
      HalfCheck& half = half_checks_[half_key];
      half.broken = out.broken;
      half.hit = out.broken ? 0 : out.hit - static_cast<std::uint32_t>(rigid);
      half.cells = out.cells;
      half.witness = out.witness;
    }
    return out;
  }
  HalfCheck& half = half_checks_[half_key];
  half.free = true;
  half.cells = sweep(rigid, motion_.size());
  out.verdict = MotionVerdict::kFree;
  out.cells = sweep(0, rigid);
  out.cells.insert(out.cells.end(), half.cells.begin(), half.cells.end());
  return out;
}

const std::vector<MotionConfig>* LocalPlanner::Configurations(const LocalMotion& motion) {
  motion_.clear();
  AppendRigidMotion(deformations_.at(motion.from_deformation), motion.X_from, motion.via,
                    motion.X_to);
  if (motion.path >= 0) {
    const DeformationPath& dp = deformations_.path(static_cast<std::uint32_t>(motion.path));
    if (!dp.prepared || !dp.valid) return nullptr;
    AppendDeformationMotion(dp, motion.from_deformation, motion.X_to);
  }
  return &motion_;
}

const std::vector<MotionConfig>& LocalPlanner::Configuration(std::uint64_t key, const Shape& shape,
                                                             const Pose& X_WO) {
  motion_.assign(1, MotionConfig{key, &shape, X_WO});
  return motion_;
}

std::size_t LocalPlanner::MemoryBytes() const {
  std::size_t bytes = half_checks_.bucket_count() * sizeof(void*) +
                      half_checks_.size() * (sizeof(std::pair<const std::uint64_t, HalfCheck>) +
                                             sizeof(void*) + kBlock);
  for (const auto& [key, half] : half_checks_) {
    (void)key;
    bytes += half.cells.capacity() * sizeof(CellKey);
  }
  return bytes;
}

}  // namespace deformd::planner
