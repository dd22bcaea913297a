// Map-change repair of RoadmapPlanner (DESIGN.md §5): which nodes and edges a changed region
// re-opens. A blocked item re-opens only when the region frees part of the witness of the
// collision that blocked it; a free item only when a filled voxel meets one of its configurations'
// grown triangle boxes (those its swept cells are made of) at the map's resolution, not merely one
// of its coarse cells.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "deformd/planner/check.h"
#include "deformd/planner/roadmap/placement.h"
#include "deformd/planner/roadmap/roadmap_planner.h"
#include "grown_boxes.h"
#include "local_planner.h"

namespace deformd::planner {
namespace {

// Whether `shape` at X_WO may meet one of `boxes` (in W, with bounds `all`), each grown by
// `margin`: every test is of bounds that hold what it tests, so a false answer is sure. In turn:
// the shape's bounds in W; then in O, against `all` in O (the thin, tilted plates fill little of
// their bounds in W) and, without `fine`, against each box (when few); then triangle by triangle,
// a run of them at once by the shape's block bounds: a triangle whose bounds in O miss `all`'s
// meets none, and one whose bounds in W, grown by `margin`, are not `fine` (when given: a closer
// test of the boxes) neither; then the samples that are not mesh vertices, each as a point (a
// checker may test them too).
template <typename Fine>
bool MayMeet(const Shape& shape, const Pose& X_WO, double margin, const std::vector<Box3>& boxes,
             const Box3& all, const Fine* fine) {
  if (shape.bounds.isEmpty()) return true;
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d centre = X_WO * shape.bounds.center();
  const Eigen::Vector3d half = X_WO.linear().cwiseAbs() * (shape.bounds.sizes() / 2) + grow;
  if (!Box3(centre - half, centre + half).intersects(all)) return false;
  const Pose X_OW = X_WO.inverse(Eigen::Isometry);
  auto in_O = [&](const Box3& b) {
    const Eigen::Vector3d c = X_OW * b.center();
    const Eigen::Vector3d h = X_OW.linear().cwiseAbs() * (b.sizes() / 2) + grow;
    return Box3(c - h, c + h);
  };
  const Box3 all_O = in_O(all);
  if (!all_O.intersects(shape.bounds)) return false;
  constexpr std::size_t kFewBoxes = 256;     // beyond, the bounds of them all decide.
  if (!fine && boxes.size() <= kFewBoxes) {  // `fine` tests them more closely below.
    bool any = false;
    for (std::size_t i = 0; !any && i < boxes.size(); ++i) {
      any = !boxes[i].isEmpty() && in_O(boxes[i]).intersects(shape.bounds);
    }
    if (!any) return false;
  }
  // A triangle whose bounds in O miss all_O's meets none; a run of them whose block bounds miss
  // it is skipped whole.
  auto triangle_may_meet = [&](const Eigen::Vector3i& t) {
    Box3 box_O(shape.vertices[t[0]]);
    box_O.extend(shape.vertices[t[1]]);
    box_O.extend(shape.vertices[t[2]]);
    if (!box_O.intersects(all_O)) return false;
    if (!fine) return true;
    Box3 box(X_WO * shape.vertices[t[0]]);
    box.extend(X_WO * shape.vertices[t[1]]);
    box.extend(X_WO * shape.vertices[t[2]]);
    return (*fine)(Box3(box.min() - grow, box.max() + grow));
  };
  if (shape.HasBlocks()) {
    const std::size_t n = shape.triangles.size();
    for (std::size_t b = 0; b < shape.block_bounds.size(); ++b) {
      const Box3& block_O = shape.block_bounds[b];
      if (!block_O.intersects(all_O)) continue;
      if (fine) {  // the block's bounds in W hold its triangles' bounds there.
        const Eigen::Vector3d c = X_WO * block_O.center();
        const Eigen::Vector3d h = X_WO.linear().cwiseAbs() * (block_O.sizes() / 2) + grow;
        if (!(*fine)(Box3(c - h, c + h))) continue;
      }
      const std::size_t end = std::min(n, (b + 1) * Shape::kBlockTriangles);
      for (std::size_t k = b * Shape::kBlockTriangles; k < end; ++k) {
        if (triangle_may_meet(shape.triangles[k])) return true;
      }
    }
  } else {
    for (const auto& t : shape.triangles) {
      if (triangle_may_meet(t)) return true;
    }
  }
  // Samples that are the mesh's vertices (plates) lie in the triangles' bounds already.
  if (!shape.triangles.empty() && SamplesAreVertices(shape)) return false;
  for (const Eigen::Vector3d& v : shape.samples) {
    if (!all_O.contains(v)) continue;
    if (!fine) return true;
    const Eigen::Vector3d w = X_WO * v;
    if ((*fine)(Box3(w - grow, w + grow))) return true;
  }
  return false;
}

}  // namespace

// The voxels (cubes of the map's leaf size, aligned on multiples of it) that a set of boxes
// meets, as bits over the boxes' bounds, and over bricks of kBrick^3 voxels which of them hold
// one: a box's voxels are those its interior meets. Not usable when the bounds span more than
// kMaxVoxels (then the caller falls back to the boxes' cells).
class RoadmapPlanner::FilledGrid {
 public:
  static constexpr double kMaxVoxels = double{1 << 26};  // 8 MB of bits.
  // Beyond, overlapping boxes are marked box by box: the difference array holds 4 bytes a voxel.
  static constexpr double kMaxCoverVoxels = double{1 << 22};  // 16 MB of counts.

  FilledGrid(const std::vector<Box3>& boxes, double resolution)
      : res_(resolution), hair_(1e-6 * resolution) {
    for (const Box3& b : boxes) {
      if (!b.isEmpty()) bounds_.extend(b);
    }
    if (bounds_.isEmpty() || !bounds_.sizes().allFinite()) return;
    lo_ = Key(bounds_.min());
    const Eigen::Array3i hi = Key(bounds_.max());
    dims_ = hi - lo_ + 1;
    if (dims_.cast<double>().prod() > kMaxVoxels) return;
    bits_.assign((static_cast<std::size_t>(dims_.cast<double>().prod()) + 63) / 64, 0u);
    brick_dims_ = (dims_ + kBrick - 1) / kBrick;
    bricks_.assign((static_cast<std::size_t>(brick_dims_.cast<double>().prod()) + 63) / 64, 0u);
    // A voxel-aligned box marks its own voxels, not its neighbours across its faces.
    std::vector<std::pair<Eigen::Array3i, Eigen::Array3i>> ranges;
    double marks = 0.0;  // voxels marked box by box, repeats counted.
    for (const Box3& b : boxes) {
      if (b.isEmpty()) continue;
      const Eigen::Array3i a = Key(b.min().array() + hair_).max(lo_);
      const Eigen::Array3i z = Key(b.max().array() - hair_).min(hi);
      if ((a > z).any()) continue;
      ranges.emplace_back(a, z);
      marks += (z - a + 1).cast<double>().prod();
    }
    const double voxels = dims_.cast<double>().prod();
    if (marks > voxels && voxels <= kMaxCoverVoxels) {
      MarkCovered(ranges);
    } else {
      for (const auto& [a, z] : ranges) {
        for (int k = a[2]; k <= z[2]; ++k) {
          for (int j = a[1]; j <= z[1]; ++j) {
            for (int i = a[0]; i <= z[0]; ++i) Mark(i, j, k);
          }
        }
      }
    }
    usable_ = true;
  }

  bool usable() const { return usable_; }
  const Box3& bounds() const { return bounds_; }

  // Whether `box` (in W) meets a marked voxel: when `touching`, also one that only shares a face,
  // edge or corner with it (closed boxes); else only one whose interior the box's interior meets.
  // @pre usable().
  bool Meets(const Box3& box, bool touching) const {
    if (!box.intersects(bounds_)) return false;
    const double h = touching ? hair_ : -hair_;
    const Eigen::Array3i a = Key(box.min().array() - h).max(lo_);
    const Eigen::Array3i z = Key(box.max().array() + h).min(lo_ + dims_ - 1);
    if ((a > z).any()) return false;
    // Brick by brick: only a brick holding a marked voxel has its voxels read.
    const Eigen::Array3i ba = (a - lo_) / kBrick, bz = (z - lo_) / kBrick;
    for (int bk = ba[2]; bk <= bz[2]; ++bk) {
      for (int bj = ba[1]; bj <= bz[1]; ++bj) {
        for (int bi = ba[0]; bi <= bz[0]; ++bi) {
          const Eigen::Array3i brick(bi, bj, bk);
          const std::size_t m = BrickIndex(brick);
          if (!((bricks_[m >> 6] >> (m & 63)) & 1u)) continue;
          const Eigen::Array3i va = (lo_ + brick * kBrick).max(a);
          const Eigen::Array3i vz = (lo_ + brick * kBrick + (kBrick - 1)).min(z);
          for (int k = va[2]; k <= vz[2]; ++k) {
            for (int j = va[1]; j <= vz[1]; ++j) {
              for (int i = va[0]; i <= vz[0]; ++i) {
                const std::size_t n = Index(i, j, k);
                if ((bits_[n >> 6] >> (n & 63)) & 1u) return true;
              }
            }
          }
        }
      }
    }
    return false;
  }

 private:
  Eigen::Array3i Key(const Eigen::Array3d& p) const {
    constexpr double kLimit = 1 << 30;
    return (p / res_).floor().max(-kLimit).min(kLimit).cast<int>();
  }
  std::size_t Index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k - lo_[2]) * static_cast<std::size_t>(dims_[1]) +
            static_cast<std::size_t>(j - lo_[1])) *
               static_cast<std::size_t>(dims_[0]) +
           static_cast<std::size_t>(i - lo_[0]);
  }
  void Mark(int i, int j, int k) {
    const std::size_t n = Index(i, j, k);
    bits_[n >> 6] |= std::uint64_t{1} << (n & 63);
    const std::size_t m = BrickIndex((Eigen::Array3i(i, j, k) - lo_) / kBrick);
    bricks_[m >> 6] |= std::uint64_t{1} << (m & 63);
  }
  // Marks the voxels of the key ranges (inclusive, within the grid) where they overlap much (a
  // change dilated voxel by voxel): each range adds ±1 at its 8 corners of a difference array,
  // whose prefix sums along the three axes count the ranges over each voxel. O(ranges + voxels).
  void MarkCovered(const std::vector<std::pair<Eigen::Array3i, Eigen::Array3i>>& ranges) {
    const Eigen::Array3i d = dims_ + 1;
    const auto at = [&d](int i, int j, int k) {
      return (static_cast<std::size_t>(k) * static_cast<std::size_t>(d[1]) +
              static_cast<std::size_t>(j)) *
                 static_cast<std::size_t>(d[0]) +
             static_cast<std::size_t>(i);
    };
    std::vector<std::int32_t> cover(static_cast<std::size_t>(d.cast<double>().prod()), 0);
    for (const auto& [a, z] : ranges) {
      const Eigen::Array3i lo = a - lo_, hi = z - lo_ + 1;
      for (int c = 0; c < 8; ++c) {
        const int i = c & 1 ? hi[0] : lo[0], j = c & 2 ? hi[1] : lo[1], k = c & 4 ? hi[2] : lo[2];
        const int odd = (c & 1) + ((c >> 1) & 1) + ((c >> 2) & 1);
        cover[at(i, j, k)] += odd % 2 == 0 ? 1 : -1;
      }
    }
    for (int k = 0; k < d[2]; ++k) {
      for (int j = 0; j < d[1]; ++j) {
        for (int i = 1; i < d[0]; ++i) cover[at(i, j, k)] += cover[at(i - 1, j, k)];
      }
    }
    for (int k = 0; k < d[2]; ++k) {
      for (int j = 1; j < d[1]; ++j) {
        for (int i = 0; i < d[0]; ++i) cover[at(i, j, k)] += cover[at(i, j - 1, k)];
      }
    }
    for (int k = 1; k < d[2]; ++k) {
      for (int j = 0; j < d[1]; ++j) {
        for (int i = 0; i < d[0]; ++i) cover[at(i, j, k)] += cover[at(i, j, k - 1)];
      }
    }
    for (int k = 0; k < dims_[2]; ++k) {
      for (int j = 0; j < dims_[1]; ++j) {
        for (int i = 0; i < dims_[0]; ++i) {
          if (cover[at(i, j, k)] > 0) Mark(lo_[0] + i, lo_[1] + j, lo_[2] + k);
        }
      }
    }
  }
  // `brick` counted from lo_ in bricks.
  std::size_t BrickIndex(const Eigen::Array3i& brick) const {
    return (static_cast<std::size_t>(brick[2]) * static_cast<std::size_t>(brick_dims_[1]) +
            static_cast<std::size_t>(brick[1])) *
               static_cast<std::size_t>(brick_dims_[0]) +
           static_cast<std::size_t>(brick[0]);
  }

  static constexpr int kBrick = 4;  // voxels a side of a brick, marked when one of its voxels is.

  double res_, hair_;
  Box3 bounds_;
  Eigen::Array3i lo_ = Eigen::Array3i::Zero(), dims_ = Eigen::Array3i::Zero();
  Eigen::Array3i brick_dims_ = Eigen::Array3i::Zero();
  std::vector<std::uint64_t> bits_, bricks_;
  bool usable_ = false;
};

// The same boxes as LocalPlanner::CellsOf (each triangle's, and each sample's that is not a mesh
// vertex, grown by one check step), tested against the filled voxels instead of turned into cells.
bool RoadmapPlanner::ConfigurationMeets(const Shape& shape, const Pose& X_WO,
                                        const FilledGrid& filled) const {
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(check_step_);
  // The whole shape first: most configurations of a motion lie far from a local change.
  if (!shape.bounds.isEmpty()) {
    const Eigen::Vector3d centre = X_WO * shape.bounds.center();
    const Eigen::Vector3d half = X_WO.linear().cwiseAbs() * (shape.bounds.sizes() / 2) + margin;
    if (!Box3(centre - half, centre + half).intersects(filled.bounds())) return false;
  }
  return internal::VisitGrownBoxes(shape, X_WO, local_->check_step(),
                                   [&filled](const Box3& box) { return filled.Meets(box, true); });
}

const std::vector<MotionConfig>* RoadmapPlanner::ItemMotion(ItemId item) {
  if (item.is_node()) {
    const Node& node = graph_->node(item.index);
    const RoadmapDeformation& d = deformations_.at(node.deformation);
    return &local_->Configuration(d.shape_key, d.shape, node.X_WO);
  }
  const Edge& edge = graph_->edge(item.index);
  const Node& a = graph_->node(edge.a);
  return local_->Configurations(
      LocalMotion{a.deformation, a.X_WO, edge.via, graph_->node(edge.b).X_WO, edge.path});
}

bool RoadmapPlanner::FreeItemMeets(ItemId item, const FilledGrid& filled) {
  const std::vector<MotionConfig>* motion = ItemMotion(item);
  if (!motion) return true;  // its shapes are not at hand: re-open.
  for (const MotionConfig& c : *motion) {
    if (ConfigurationMeets(*c.shape, c.X_WO, filled)) return true;
  }
  return false;
}

void RoadmapPlanner::MarkBlocked(ItemId item, const MotionConfig& c, std::size_t config,
                                 const Box3& witness) {
  graph_->Settle(item,
                 Verdict::Collided(local_->BlockedCells(*c.shape, c.X_WO, witness), witness,
                                   item.is_edge() ? static_cast<std::uint32_t>(config) : kNoHit));
}

// Exact because the item was free on the map before the change: each voxel and obstacle it could
// meet now that it did not meet then is one the change filled, so `part` (holding all of those)
// answers for the whole new map. Only configurations whose bounds meet a filled box can meet one:
// the others are not checked.
RoadmapPlanner::Resolved RoadmapPlanner::ResolveFree(
    ItemId item, const std::vector<Box3>& filled, const FilledGrid& grid,
    const std::function<const CollisionChecker&()>& part, std::size_t* checks) {
  const std::vector<MotionConfig>* motion = ItemMotion(item);
  if (!motion) return Resolved::kUnsure;
  const auto fine = [&grid](const Box3& box) { return grid.Meets(box, true); };
  // Only the motion's configurations are checked (not the moves between them): their triangles'
  // own bounds decide, grown by a hair far above rounding (the filled voxels are closed boxes).
  const double hair = 1e-3 * resolution_;
  for (std::size_t i = 0; i < motion->size(); ++i) {
    const MotionConfig& c = (*motion)[i];
    if (!MayMeet(*c.shape, c.X_WO, hair, filled, grid.bounds(), grid.usable() ? &fine : nullptr)) {
      continue;
    }
    ++*checks;
    Box3 witness;
    if (part().FindCollision(c.key, *c.shape, c.X_WO, &witness)) {
      MarkBlocked(item, c, i, witness);
      return Resolved::kBlocked;
    }
  }
  return Resolved::kFree;
}

ChangeReport RoadmapPlanner::ApplyChange(const ChangedRegion& region) {
  return ApplyChangeWith(region, nullptr);
}

ChangeReport RoadmapPlanner::ApplyChange(const ChangedRegion& region, const CollisionChecker& now) {
  DEFORMD_REQUIRE(now.version() == region.to_version,
                  "the checker answers for map version " + std::to_string(now.version()) +
                      ", the change leads to version " + std::to_string(region.to_version));
  DEFORMD_REQUIRE(!(std::abs(now.resolution() - resolution_) > 1e-9 * std::max(1.0, resolution_)),
                  "the map's resolution differs from the roadmap's");
  return ApplyChangeWith(region, &now);
}

void RoadmapPlanner::ReopenForRepair(ItemId item, ChangeReport* report) {
  graph_->Reopen(item);
  ++(item.is_node() ? report->nodes_marked : report->edges_marked);
}

// A free item stays free where space only emptied: it can change only where a filled voxel meets
// one of its configurations (grown by a check step, as its cells are). With the new map's checker,
// those configurations are checked against the filled part of it; without, the item re-opens.
void RoadmapPlanner::RepairFilled(const ChangedRegion& region, const CollisionChecker* now,
                                  ChangeReport* report) {
  std::vector<ItemId> free;
  for (std::uint32_t dense : graph_->cells().ItemsTouching(region.filled)) {
    const ItemId item = ItemId::FromDense(dense);
    if (graph_->state(item) == CheckState::kFree) free.push_back(item);
  }
  if (free.empty()) return;
  const FilledGrid filled(region.filled, resolution_);
  // The filled part is made at the first configuration that may meet a filled voxel: most changes
  // that touch an item's cells meet none of its configurations.
  std::unique_ptr<CollisionChecker> filled_part;
  bool part_made = false;
  const std::function<const CollisionChecker&()> part = [&]() -> const CollisionChecker& {
    if (!part_made) {
      filled_part = now->FilledPart(region);
      part_made = true;
    }
    return filled_part ? *filled_part : *now;
  };
  for (const ItemId item : free) {
    if (!now) {
      if (!filled.usable() || FreeItemMeets(item, filled)) ReopenForRepair(item, report);
      continue;
    }
    switch (ResolveFree(item, region.filled, filled, part, &report->checks)) {
      case Resolved::kFree:
        break;
      case Resolved::kBlocked:
        ++(item.is_node() ? report->nodes_resolved : report->edges_resolved);
        break;
      case Resolved::kUnsure:
        ReopenForRepair(item, report);
        break;
    }
  }
}

// A blocked item stays blocked while its witness stays: it re-opens when the region frees part of
// it (without a witness, when a freed box meets its cells: those of the whole colliding
// configuration).
std::vector<ItemId> RoadmapPlanner::RepairFreed(const ChangedRegion& region, ChangeReport* report) {
  std::vector<ItemId> blocked;
  for (std::uint32_t dense : graph_->cells().ItemsTouching(region.freed)) {
    const ItemId item = ItemId::FromDense(dense);
    if (graph_->state(item) == CheckState::kBlocked) blocked.push_back(item);
  }
  std::vector<ItemId> unblocked;
  if (blocked.empty()) return unblocked;
  const FilledGrid freed(region.freed, resolution_);
  for (const ItemId item : blocked) {
    const Box3 witness = graph_->witness(item);
    bool gone = witness.isEmpty();
    if (!gone && freed.usable()) gone = freed.Meets(witness, false);
    for (std::size_t i = 0; !gone && !freed.usable() && i < region.freed.size(); ++i) {
      gone = witness.intersects(region.freed[i]);
    }
    if (gone) {
      ReopenForRepair(item, report);
      unblocked.push_back(item);
    }
  }
  return unblocked;
}

// With the new map's checker: a re-opened node is one check from its state, and a re-opened
// edge's configuration that collided last often still does (then it is blocked again). Each such
// blocked item would otherwise cost the query a check and a search.
void RoadmapPlanner::RecheckUnblocked(const std::vector<ItemId>& unblocked,
                                      const CollisionChecker& now, ChangeReport* report) {
  for (const ItemId item : unblocked) {
    if (item.is_node()) {
      const std::size_t checks = local_->counts().checks;
      CheckNode(item.index, now);
      report->checks += local_->counts().checks - checks;
      --report->nodes_marked;
      ++report->nodes_resolved;
      continue;
    }
    const Edge& edge = graph_->edge(item.index);
    const std::vector<MotionConfig>* motion = ItemMotion(item);
    if (!motion || edge.hit >= motion->size()) continue;
    const MotionConfig& c = (*motion)[edge.hit];
    ++report->checks;
    const Contact contact = local_->Check(c.key, *c.shape, c.X_WO, now);
    if (contact.placed != Placement::kCollides) continue;
    MarkBlocked(item, c, edge.hit, contact.witness);
    --report->edges_marked;
    ++report->edges_resolved;
  }
}

ChangeReport RoadmapPlanner::ApplyChangeWith(const ChangedRegion& region,
                                             const CollisionChecker* now) {
  ChangeReport report;
  local_->ForgetHalfChecks();  // checks of shared deformation halves hold for one map version.
  if (region.from_version != map_version_) {
    ResetAll();
    report.full_reset = true;
    report.nodes_marked = graph_->nodes().size();
    report.edges_marked = graph_->edges().size();
  } else if (!region.sided) {  // each box may have gone either way: everything it touches.
    for (std::uint32_t dense : graph_->cells().ItemsTouching(region.boxes)) {
      const ItemId item = ItemId::FromDense(dense);
      if (graph_->state(item) != CheckState::kUnchecked) ReopenForRepair(item, &report);
    }
  } else {
    RepairFilled(region, now, &report);
    const std::vector<ItemId> unblocked = RepairFreed(region, &report);
    if (now) RecheckUnblocked(unblocked, *now, &report);
  }
  map_version_ = region.to_version;
  return report;
}

RoadmapPlanner::CheckState RoadmapPlanner::CheckFromScratch(bool edge, std::uint32_t i,
                                                            const CollisionChecker& checker) {
  const LocalPlanner::Counts counts = local_->counts();
  auto blocked_if = [&](bool b) {
    local_->RestoreCounts(counts);
    return b ? CheckState::kBlocked : CheckState::kFree;
  };
  auto collides = [&](const MotionConfig& c) {
    return local_->Check(c.key, *c.shape, c.X_WO, checker).placed != Placement::kFree;
  };
  if (!edge) {
    const Node& node = graph_->nodes().at(i);
    const RoadmapDeformation& d = deformations_.at(node.deformation);
    return blocked_if(collides(MotionConfig{d.shape_key, &d.shape, node.X_WO}));
  }
  const Edge& e = graph_->edges().at(i);
  if (e.path >= 0 && !deformations_.Prepare(static_cast<std::uint32_t>(e.path), solver_)) {
    return blocked_if(true);
  }
  const Node& a = graph_->node(e.a);
  const std::vector<MotionConfig>* motion = local_->Configurations(
      LocalMotion{a.deformation, a.X_WO, e.via, graph_->node(e.b).X_WO, e.path});
  DEFORMD_DEMAND(motion != nullptr, "a walked deformation path has no shapes");
  for (const MotionConfig& c : *motion) {
    if (collides(c)) return blocked_if(true);
  }
  return blocked_if(false);
}

}  // namespace deformd::planner
