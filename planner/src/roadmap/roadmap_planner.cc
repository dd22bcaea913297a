#include "deformd/planner/roadmap/roadmap_planner.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "deformd/planner/check.h"

// nanoflann's dynamic index copies a partly initialised bounding box (harmless; GCC 12 warns).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <nanoflann.hpp>
#pragma GCC diagnostic pop

#include "deformd/planner/roadmap/placement.h"
#include "grown_boxes.h"
#include "local_planner.h"

namespace deformd::planner {
const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kNoPath:
      return "no_path";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
  }
  return "unknown";
}

const char* ToString(EndRefusal refusal) {
  switch (refusal) {
    case EndRefusal::kNone:
      return "none";
    case EndRefusal::kWrongSize:
      return "wrong_size";
    case EndRefusal::kOutOfRange:
      return "out_of_range";
    case EndRefusal::kNonFinitePose:
      return "non_finite_pose";
    case EndRefusal::kNoEquilibrium:
      return "no_equilibrium";
    case EndRefusal::kUnstable:
      return "unstable";
    case EndRefusal::kBeyondElasticLimit:
      return "beyond_elastic_limit";
    case EndRefusal::kOutsideWorkspace:
      return "outside_workspace";
    case EndRefusal::kInCollision:
      return "in_collision";
    case EndRefusal::kInUnknownSpace:
      return "in_unknown_space";
    case EndRefusal::kTooClose:
      return "too_close";
  }
  return "unknown";
}

const char* ToString(BudgetLimit limit) {
  switch (limit) {
    case BudgetLimit::kNone:
      return "none";
    case BudgetLimit::kDeadline:
      return "deadline";
    case BudgetLimit::kNodeBudget:
      return "node_budget";
    case BudgetLimit::kEdgeBudget:
      return "edge_budget";
    case BudgetLimit::kRoadmapCap:
      return "roadmap_cap";
    case BudgetLimit::kCollisionChecks:
      return "collision_check_budget";
  }
  return "unknown";
}

const char* ToString(PathQuality quality) {
  switch (quality) {
    case PathQuality::kBest:
      return "best";
    case PathQuality::kFirst:
      return "first";
  }
  return "unknown";
}

const char* ToString(ReturnedPath returned) {
  switch (returned) {
    case ReturnedPath::kBest:
      return "best";
    case ReturnedPath::kFirst:
      return "first";
    case ReturnedPath::kBestByDeadline:
      return "best_by_deadline";
  }
  return "unknown";
}

// A KD tree (nanoflann) over the R^6 placement coordinates of the nodes of one deformation.
class RoadmapPlanner::PlacementIndex {
 public:
  PlacementIndex() : tree_(6, *this, nanoflann::KDTreeSingleIndexAdaptorParams(12), 1u << 24) {}

  void Add(std::uint32_t node, const Vector6d& p) {
    std::array<double, 6> a;
    for (int i = 0; i < 6; ++i) a[i] = p[i];
    points_.push_back(a);
    nodes_.push_back(node);
    const auto i = static_cast<std::uint32_t>(points_.size() - 1);
    tree_.addPoints(i, i);
  }

  // Appends up to k (node, squared embedding distance) pairs nearest p.
  void Nearest(const Vector6d& p, std::size_t k,
               std::vector<std::pair<std::uint32_t, double>>* out) const {
    k = std::min(k, points_.size());
    if (k == 0) return;
    std::vector<std::uint32_t> idx(k);
    std::vector<double> dist(k);
    nanoflann::KNNResultSet<double, std::uint32_t> result(k);
    result.init(idx.data(), dist.data());
    const std::array<double, 6> q{p[0], p[1], p[2], p[3], p[4], p[5]};
    tree_.findNeighbors(result, q.data(), nanoflann::SearchParams());
    for (std::size_t i = 0; i < result.size(); ++i) out->emplace_back(nodes_[idx[i]], dist[i]);
  }

  std::size_t kdtree_get_point_count() const { return points_.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return points_[i][d]; }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }

 private:
  std::vector<std::array<double, 6>> points_;
  std::vector<std::uint32_t> nodes_;
  nanoflann::KDTreeSingleIndexDynamicAdaptor<
      nanoflann::L2_Simple_Adaptor<double, PlacementIndex, double, std::uint32_t>, PlacementIndex,
      6, std::uint32_t>
      tree_;
};

namespace {

// How many recent queries' ends eviction keeps what lies near.
constexpr std::size_t kRecentEnds = 32;

// A query end's warm solve from the nearest library deformation: one that has not converged in
// this many Newton iterations is not going to (the pipe's ran all 200 of the library's and failed,
// 0.2 s per end, where the cold solve after it takes 4 ms; the plates' converge in 18-27).
constexpr int kWarmEndIterations = 50;

SolverOptions WarmEndOptions(SolverOptions options) {
  options.max_iterations = std::min(options.max_iterations, kWarmEndIterations);
  return options;
}

}  // namespace

RoadmapPlanner::RoadmapPlanner(const DeformationLibrary& library, const PlacementBounds& bounds,
                               const RoadmapOptions& options, double map_resolution,
                               std::uint64_t seed)
    : library_(library),
      bounds_(bounds),
      options_(options),
      seed_(seed),
      rng_(seed),
      deformations_(library, options.check_step > 0.0 ? options.check_step
                                                      : 0.5 * std::max(map_resolution, 1e-6)),
      solver_(library.model(), library.build_options().solver),
      end_solver_(library.model(), WarmEndOptions(library.build_options().solver)),
      resolution_(map_resolution) {
  DEFORMD_REQUIRE(map_resolution > 0.0, "map resolution must be positive");
  DEFORMD_REQUIRE(!bounds.workspace.isEmpty(), "workspace bounds are empty");
  DEFORMD_REQUIRE(!bounds.origin.isEmpty(), "placement origin bounds are empty");
  for (const Box3& b : bounds.origin_boxes) {
    DEFORMD_REQUIRE(!b.isEmpty() && bounds.origin.contains(b),
                    "placement origin bounds: a box is empty or outside the box covering them (set "
                    "the boxes with SetOriginBoxes)");
  }
  DEFORMD_REQUIRE(!(bounds.rpy_max.array() < bounds.rpy_min.array()).any(),
                  "orientation bounds: a maximum is below its minimum");
  DEFORMD_REQUIRE(options.placements_per_deformation >= 1 && options.neighbors >= 1 &&
                      options.enhancement_nodes >= 0 && options.walk_reflections >= 0 &&
                      options.walk_steps >= 1 && !(options.check_step < 0.0) &&
                      !(options.cell_size < 0.0) && options.query_connections >= 1 &&
                      options.shortcut_attempts >= 0,
                  "roadmap options: N, K, walk steps and query connections must be >= 1; M, "
                  "reflections, shortcut attempts, check step and cell size must be >= 0");
  DEFORMD_REQUIRE(library.num_deformations() != 0, "the library holds no deformation");
  check_step_ = deformations_.max_step();
  graph_ = std::make_unique<RoadmapGraph>(
      options.cell_size > 0.0 ? options.cell_size : std::max(4.0 * map_resolution, 0.02));
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(check_step_ + graph_->cells().cell_size());
  const Box3 domain(bounds.workspace.min() - grow, bounds.workspace.max() + grow);
  local_ = std::make_unique<LocalPlanner>(bounds_.workspace, check_step_, deformations_, solver_,
                                          graph_->cells(), domain);
  for (std::size_t i = 0; i < deformations_.size(); ++i) {
    radius_ = std::max(radius_, deformations_.at(static_cast<std::uint32_t>(i)).radius);
    placement_index_.push_back(std::make_unique<PlacementIndex>());
  }
}

RoadmapPlanner::~RoadmapPlanner() = default;

// ---------------------------------------------------------------------------------------------
// Collision checks and cells.

std::size_t RoadmapPlanner::total_collision_checks() const { return local_->counts().checks; }

bool RoadmapPlanner::CheckNode(std::uint32_t n, const CollisionChecker& checker) {
  const Node& node = graph_->node(n);
  if (node.state != CheckState::kUnchecked) return node.state == CheckState::kFree;
  const RoadmapDeformation& d = deformations_.at(node.deformation);
  const Contact contact = local_->Check(d.shape_key, d.shape, node.X_WO, checker,
                                        node.prepaid != 0 && node.prepaid == queries_);
  switch (contact.placed) {
    case Placement::kFree:
      graph_->Settle(ItemId::Node(n), Verdict::Free(local_->CellsOf(d.shape, node.X_WO)));
      break;
    case Placement::kCollides:
      graph_->Settle(ItemId::Node(n),
                     Verdict::Collided(local_->BlockedCells(d.shape, node.X_WO, contact.witness),
                                       contact.witness));
      break;
    case Placement::kOutside:
      graph_->Settle(ItemId::Node(n), Verdict::Broken());
      break;
  }
  ++node_checks_;
  node_checks_blocked_ += contact.placed != Placement::kFree;
  return contact.placed == Placement::kFree;
}

// A lazy node check saves a check when no search proposes the node, but a node that a search
// proposes and that is blocked costs a whole search repair, far more than a check. Where most
// placements are blocked (a plate in a narrow passage), checking each as growth adds it keeps
// the search off them; where most are free, checking them lazily saves most checks. The choice
// follows the node checks made so far, so it is the same for the same seed and map.
bool RoadmapPlanner::CheckPlacementsEagerly() const {
  constexpr std::size_t kLeastChecks = 32;
  return node_checks_ >= kLeastChecks && 2 * node_checks_blocked_ > node_checks_;
}

RoadmapPlanner::Motion RoadmapPlanner::CheckEdge(std::uint32_t e, const CollisionChecker& checker,
                                                 std::size_t limit) {
  auto cached = [&] {
    return graph_->edges()[e].state == CheckState::kFree ? Motion::kFree : Motion::kBlocked;
  };
  if (graph_->edges()[e].state != CheckState::kUnchecked) {
    // A free edge of a loaded roadmap may name a deformation path not yet walked in this process:
    // walk it now (the path's states are what the returned path is made of).
    if (graph_->edges()[e].state == CheckState::kFree && graph_->edges()[e].path >= 0 &&
        !deformations_.Prepare(static_cast<std::uint32_t>(graph_->edges()[e].path), solver_)) {
      graph_->Settle(ItemId::Edge(e), Verdict::Broken());
    }
    return cached();
  }
  const Edge& edge = graph_->edge(e);
  if (edge.verified == 0) ++query_edge_checks_;
  const RoadmapGraph::Node& a = graph_->node(edge.a);
  const RoadmapGraph::Node& b = graph_->node(edge.b);
  MotionQuery query;
  query.to_node = edge.b;
  query.to_checked = b.state == CheckState::kFree;
  query.limit = limit;
  query.verified = edge.verified;
  query.hit = edge.hit;
  MotionCheck check = local_->CheckMotion(
      LocalMotion{a.deformation, a.X_WO, edge.via, b.X_WO, edge.path}, query, checker);
  switch (check.verdict) {
    case MotionVerdict::kPending:
      if (query.verified == 0 && check.verified > 0) partly_checked_.push_back(e);
      graph_->SetVerified(e, check.verified);
      return Motion::kPending;
    case MotionVerdict::kFree:
      graph_->Settle(ItemId::Edge(e), Verdict::Free(std::move(check.cells)));
      return Motion::kFree;
    case MotionVerdict::kBlocked:
      break;
  }
  if (check.broken) {
    graph_->Settle(ItemId::Edge(e), Verdict::Broken());
  } else {
    graph_->Settle(ItemId::Edge(e),
                   Verdict::Collided(std::move(check.cells), check.witness, check.hit));
  }
  return Motion::kBlocked;
}

// ---------------------------------------------------------------------------------------------
// Building the graph.

std::int64_t RoadmapPlanner::PathBetween(std::uint32_t da, std::uint32_t db) const {
  for (std::uint32_t p : deformations_.at(da).paths) {
    if (deformations_.Other(p, da) == db) return p;
  }
  return -1;
}

double RoadmapPlanner::EdgeLength(std::uint32_t a, std::uint32_t b, const std::vector<Pose>& via,
                                  std::int64_t path) const {
  double length = 0.0;
  Pose X0 = graph_->nodes()[a].X_WO;
  for (std::size_t leg = 0; leg <= via.size(); ++leg) {
    const Pose& X1 = leg < via.size() ? via[leg] : graph_->nodes()[b].X_WO;
    length += PlacementDistance(X0, X1, radius_);
    X0 = X1;
  }
  if (path >= 0) length += deformations_.path(static_cast<std::uint32_t>(path)).distance;
  return length;
}

std::uint32_t RoadmapPlanner::AddNode(std::uint32_t deformation, const Pose& X_WO,
                                      std::uint32_t prepaid) {
  ++query_nodes_added_;
  const std::uint32_t n = graph_->AddNode(deformation, X_WO, prepaid);
  if (components_valid_) component_.push_back(n);
  AddToPlacementIndex(n, deformation, X_WO);
  return n;
}

void RoadmapPlanner::ClearPlacementIndex() {
  for (auto& index : placement_index_) index = std::make_unique<PlacementIndex>();
}

void RoadmapPlanner::AddToPlacementIndex(std::uint32_t n, std::uint32_t deformation,
                                         const Pose& X_WO) {
  while (placement_index_.size() <= deformation) {
    placement_index_.push_back(std::make_unique<PlacementIndex>());
  }
  placement_index_[deformation]->Add(n, PlacementCoordinates(X_WO, radius_));
}

std::uint32_t RoadmapPlanner::AddEdge(std::uint32_t a, std::uint32_t b, std::vector<Pose> via,
                                      std::int64_t path) {
  ++query_edges_added_;
  const double length = EdgeLength(a, b, via, path);
  const std::uint32_t e = graph_->AddEdge(a, b, std::move(via), path, length);
  if (components_valid_) {
    if (graph_->node(a).state == CheckState::kBlocked ||
        graph_->node(b).state == CheckState::kBlocked) {
      components_valid_ = false;
    } else {
      component_[FindComponent(a)] = FindComponent(b);
    }
  }
  return e;
}

// §4.3 node connection: the K nearest by d = d_d + d_r among the nodes of the same deformation and
// of the deformations one deformation path away; edges stay unchecked until a search wants them.
void RoadmapPlanner::Connect(std::uint32_t n) {
  const std::uint32_t d = graph_->nodes()[n].deformation;
  const Vector6d p = PlacementCoordinates(graph_->nodes()[n].X_WO, radius_);
  const auto k = static_cast<std::size_t>(options_.neighbors);
  std::vector<std::tuple<double, std::uint32_t, std::int64_t>> candidates;
  std::vector<std::pair<std::uint32_t, double>> found;
  auto gather = [&](std::uint32_t c, std::int64_t path, double dd) {
    if (c >= placement_index_.size()) return;
    found.clear();
    placement_index_[c]->Nearest(p, k + 1, &found);
    for (const auto& [m, dist2] : found) {
      (void)dist2;
      if (m == n || graph_->nodes()[m].state == CheckState::kBlocked) continue;
      candidates.emplace_back(
          dd + PlacementDistance(graph_->nodes()[n].X_WO, graph_->nodes()[m].X_WO, radius_), m,
          path);
    }
  };
  gather(d, -1, 0.0);
  if (!options_.rigid) {
    for (std::uint32_t path : deformations_.at(d).paths) {
      const DeformationPath& dp = deformations_.path(path);
      if (dp.prepared && !dp.valid) continue;
      gather(deformations_.Other(path, d), path, dp.distance);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::size_t made = 0;
  for (const auto& [dist, m, path] : candidates) {
    (void)dist;
    if (made >= k) break;
    const bool exists = std::any_of(
        graph_->nodes()[n].edges.begin(), graph_->nodes()[n].edges.end(),
        [&, m = m](auto e) { return graph_->edges()[e].a == m || graph_->edges()[e].b == m; });
    if (exists) continue;
    AddEdge(n, m, {}, path);
    ++made;
  }
}

void PlacementBounds::SetOriginBoxes(std::vector<Box3> boxes) {
  origin = Box3();
  for (const Box3& b : boxes) origin.extend(b);
  origin_boxes = std::move(boxes);
}

std::vector<Box3> PlacementBounds::OriginBoxes() const {
  return origin_boxes.empty() ? std::vector<Box3>{origin} : origin_boxes;
}

bool PlacementBounds::ContainsOrigin(const Eigen::Vector3d& p) const {
  if (origin_boxes.empty()) return origin.contains(p);
  for (const Box3& b : origin_boxes) {
    if (b.contains(p)) return true;
  }
  return false;
}

Eigen::Vector3d PlacementBounds::SampleOrigin(std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Box3* box = &origin;
  if (origin_boxes.size() == 1) box = &origin_boxes.front();
  if (origin_boxes.size() > 1) {
    double total = 0.0;
    for (const Box3& b : origin_boxes) total += b.volume();
    const bool by_count = !(total > 0.0);
    double pick = unit(rng) * (by_count ? static_cast<double>(origin_boxes.size()) : total);
    box = &origin_boxes.back();
    for (const Box3& b : origin_boxes) {
      pick -= by_count ? 1.0 : b.volume();
      if (pick < 0.0) {
        box = &b;
        break;
      }
    }
  }
  Eigen::Vector3d xyz;
  for (int i = 0; i < 3; ++i) {
    xyz[i] = box->min()[i] + unit(rng) * (box->max()[i] - box->min()[i]);
  }
  return xyz;
}

Pose RoadmapPlanner::SamplePlacement() {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Eigen::Vector3d xyz, rpy;
  if (bounds_.origin_boxes.size() > 1) {
    xyz = bounds_.SampleOrigin(rng_);
    for (int i = 0; i < 3; ++i) {
      rpy[i] = bounds_.rpy_min[i] + unit(rng_) * (bounds_.rpy_max[i] - bounds_.rpy_min[i]);
    }
    return PoseFromXyzRpy(xyz, rpy);
  }
  // One box: origin and orientation draws interleaved per axis, as roadmaps were always grown.
  const Box3& box = bounds_.origin_boxes.empty() ? bounds_.origin : bounds_.origin_boxes.front();
  for (int i = 0; i < 3; ++i) {
    xyz[i] = box.min()[i] + unit(rng_) * (box.max()[i] - box.min()[i]);
    rpy[i] = bounds_.rpy_min[i] + unit(rng_) * (bounds_.rpy_max[i] - bounds_.rpy_min[i]);
  }
  return PoseFromXyzRpy(xyz, rpy);
}

std::vector<std::uint32_t> RoadmapPlanner::AllowedDeformations() const {
  if (options_.rigid) return {rigid_deformation_};
  std::vector<std::uint32_t> all(deformations_.num_library());
  std::iota(all.begin(), all.end(), 0u);
  return all;
}

BudgetLimit RoadmapPlanner::SearchLimit(const WorkBudget& budget,
                                        std::size_t checks_at_start) const {
  if (local_->counts().checks - checks_at_start >= budget.max_collision_checks) {
    return BudgetLimit::kCollisionChecks;
  }
  return PastDeadline(budget) ? BudgetLimit::kDeadline : BudgetLimit::kNone;
}

BudgetLimit RoadmapPlanner::GrowthLimit(const WorkBudget& budget,
                                        std::size_t checks_at_start) const {
  const BudgetLimit limit = SearchLimit(budget, checks_at_start);
  if (limit != BudgetLimit::kNone) return limit;
  if (query_nodes_added_ >= budget.max_new_nodes) return BudgetLimit::kNodeBudget;
  if (query_edges_added_ >= budget.max_new_edges) return BudgetLimit::kEdgeBudget;
  if (graph_->nodes().size() >= budget.max_nodes) return BudgetLimit::kRoadmapCap;
  return BudgetLimit::kNone;
}

std::string RoadmapPlanner::BudgetMessage(BudgetLimit limit, const WorkBudget& budget,
                                          std::size_t checks_at_start) const {
  std::ostringstream why;
  why << "no path: ";
  switch (limit) {
    case BudgetLimit::kDeadline:
      why << "the deadline passed";
      break;
    case BudgetLimit::kNodeBudget:
      why << "the request's node budget ran out (" << query_nodes_added_ << " nodes added, "
          << "max_new_nodes " << budget.max_new_nodes << ")";
      break;
    case BudgetLimit::kEdgeBudget:
      why << "the request's edge budget ran out (" << query_edges_added_ << " edges added, "
          << "max_new_edges " << budget.max_new_edges << ")";
      break;
    case BudgetLimit::kRoadmapCap:
      why << "the roadmap is at its cap with nothing left to evict (" << graph_->nodes().size()
          << " nodes, max_nodes " << budget.max_nodes;
      if (budget.max_memory_bytes > 0) {
        why << "; " << MemoryEstimate().total() / (1 << 20) << " MB, max "
            << budget.max_memory_bytes / (1 << 20) << " MB";
      }
      why << ")";
      break;
    case BudgetLimit::kCollisionChecks:
      why << "the collision-check budget ran out (" << local_->counts().checks - checks_at_start
          << " checks, max_collision_checks " << budget.max_collision_checks << ")";
      break;
    case BudgetLimit::kNone:
      why << "the roadmap holds none";
      break;
  }
  why << "; roadmap " << graph_->nodes().size() << " nodes, " << graph_->edges().size()
      << " edges, kept for the "
      << "next query";
  return why.str();
}

bool RoadmapPlanner::PastDeadline(const WorkBudget& budget) {
  if (budget.cancelled != nullptr && budget.cancelled->load(std::memory_order_relaxed)) {
    return true;
  }
  return budget.deadline && std::chrono::steady_clock::now() >= *budget.deadline;
}

// §4.3 enhancement: a random walk at the node's deformation, in straight legs of at most
// walk_steps steps (each moving no surface point more than a check step), reflected in a new
// random direction when a step collides, up to walk_reflections times.
void RoadmapPlanner::RandomWalk(std::uint32_t from, const CollisionChecker& checker) {
  const std::uint32_t d = graph_->nodes()[from].deformation;
  const RoadmapDeformation& def = deformations_.at(d);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Pose X = graph_->nodes()[from].X_WO;
  std::vector<Pose> legs;
  local_->StartSweep();
  for (int r = 0; r <= options_.walk_reflections; ++r) {
    Vector6d u;
    for (int i = 0; i < 6; ++i) u[i] = gauss(rng_);
    u.normalize();
    const double per_unit = u.head<3>().norm() + u.tail<3>().norm() * def.radius / radius_;
    const double h = check_step_ / std::max(per_unit, 1e-12);
    const Eigen::Vector3d dt = h * u.head<3>();
    const Eigen::Vector3d dw = h * u.tail<3>() / radius_;
    // Keep each leg's turn below π so the leg is the geodesic InterpolatePlacement reproduces.
    const int max_steps =
        std::min(options_.walk_steps, static_cast<int>(3.0 / std::max(dw.norm(), 1e-12)));
    int taken = 0;
    const Pose leg_start = X;
    for (int s = 1; s <= max_steps; ++s) {
      Pose next = Pose::Identity();
      next.linear() =
          Eigen::AngleAxisd(s * dw.norm(), dw.normalized()).toRotationMatrix() * leg_start.linear();
      if (dw.norm() <= 0.0) next.linear() = leg_start.linear();
      next.translation() = leg_start.translation() + s * dt;
      if (local_->Check(def.shape_key, def.shape, next, checker).placed != Placement::kFree) break;
      local_->Sweep(def.shape, next);
      X = next;
      taken = s;
    }
    if (taken > 0) legs.push_back(X);
  }
  if (legs.empty()) return;
  legs.pop_back();  // the last leg ends at the new node.
  std::vector<CellKey> swept = local_->TakeSweep();
  const std::uint32_t n = AddNode(d, X);
  graph_->Settle(ItemId::Node(n), Verdict::Free(local_->CellsOf(def.shape, X)));
  const std::uint32_t e = AddEdge(from, n, std::move(legs), -1);
  graph_->Settle(ItemId::Edge(e), Verdict::Free(std::move(swept)));
  Connect(n);
}

bool RoadmapPlanner::Grow(const CollisionChecker& checker, const WorkBudget& budget,
                          std::size_t checks_at_start) {
  const std::vector<std::uint32_t> allowed = AllowedDeformations();
  std::uniform_int_distribution<std::size_t> pick(0, allowed.size() - 1);
  // §4.3 node generation: N collision-free placements of one deformation.
  const std::uint32_t d = allowed[pick(rng_)];
  const RoadmapDeformation& def = deformations_.at(d);
  // Lazy PRM (Bohlin & Kavraki): a placement inside the workspace becomes an unchecked node,
  // checked against the map only when a search first proposes a path through it, unless most
  // node checks so far found their placement blocked (CheckPlacementsEagerly). Each placement
  // counts as one check of the work budget now, as when every placement was checked here, so a
  // budget buys no larger roadmap than before (a held-rigid planner still spends it all and finds
  // no path); its own check, eager or lazy, is then not counted again.
  for (int i = 0; i < options_.placements_per_deformation; ++i) {
    if (OutOfWork(budget, checks_at_start)) return false;
    const Pose X = SamplePlacement();
    local_->CountCheck();
    if (!local_->InsideWorkspace(def.shape, X)) continue;
    const std::uint32_t n = AddNode(d, X, queries_);
    Connect(n);
    if (CheckPlacementsEagerly()) CheckNode(n, checker);
  }
  // §4.3 enhancement: M walks from nodes drawn with weight 1 / (deg + 1).
  std::vector<char> allowed_mask(deformations_.size(), 0);
  for (std::uint32_t a : allowed) allowed_mask[a] = 1;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int j = 0; j < options_.enhancement_nodes; ++j) {
    if (OutOfWork(budget, checks_at_start)) return false;
    std::vector<double> weight(graph_->nodes().size(), 0.0);
    double total = 0.0;
    for (std::size_t i = 0; i < graph_->nodes().size(); ++i) {
      if (graph_->nodes()[i].state != CheckState::kFree ||
          !allowed_mask[graph_->nodes()[i].deformation])
        continue;
      std::size_t degree = 0;
      for (auto e : graph_->nodes()[i].edges)
        degree += graph_->edges()[e].state != CheckState::kBlocked;
      weight[i] = 1.0 / (static_cast<double>(degree) + 1.0);
      total += weight[i];
    }
    if (total <= 0.0) break;
    double r = unit(rng_) * total;
    std::size_t chosen = 0;
    for (; chosen + 1 < graph_->nodes().size(); ++chosen) {
      if (weight[chosen] > 0.0 && r < weight[chosen]) break;
      r -= weight[chosen];
    }
    if (weight[chosen] <= 0.0) continue;
    RandomWalk(static_cast<std::uint32_t>(chosen), checker);
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Search: fewest deformation changes first, then the shortest length (§4.3), over nodes and edges
// not known to be blocked.

// Lifelong Planning A* on (changes, length), with a consistent bound on both parts to the goal:
// - changes: every edge that changes deformation follows one deformation path of the set, so the
//   fewest deformation paths from a node's deformation to the goal's (breadth first over the set)
//   is a lower bound that drops by at most 1 along an edge, and only along one that changes;
// - length: d_r to the goal (d_r is a metric and every edge is at least the d_r between its ends;
//   scaled a hair below 1 against rounding).
// A pair bound consistent in each part is consistent in the lexicographic order, so the search
// still returns a cheapest path; the first part keeps it from spreading over deformations that
// lead away from the goal's. A search for a path other than the proven best inflates the length
// part by kFirstLengthWeight (the changes part stays as it is): the fewest changes still, a
// length within the weight.
double RoadmapPlanner::LengthWeight(ReturnedPath returned) {
  return returned == ReturnedPath::kBest ? 1.0 : kFirstLengthWeight;
}

void RoadmapPlanner::ResetSearch(std::uint32_t start, std::uint32_t goal, ReturnedPath returned) {
  constexpr int kUnreachable = std::numeric_limits<int>::max();
  std::vector<int> changes_to_goal(deformations_.size(), kUnreachable);
  std::vector<std::uint32_t> frontier{graph_->node(goal).deformation};
  changes_to_goal[frontier[0]] = 0;
  for (std::size_t i = 0; i < frontier.size(); ++i) {
    const std::uint32_t d = frontier[i];
    for (std::uint32_t p : deformations_.at(d).paths) {
      const std::uint32_t o = deformations_.Other(p, d);
      if (changes_to_goal[o] != kUnreachable) continue;
      changes_to_goal[o] = changes_to_goal[d] + 1;
      frontier.push_back(o);
    }
  }
  const Pose X_goal = graph_->node(goal).X_WO;
  auto heuristic = [this, X_goal, changes_to_goal = std::move(changes_to_goal)](std::uint32_t n) {
    const Node& node = graph_->node(n);
    const int changes = changes_to_goal[node.deformation];
    if (changes == kUnreachable) return SearchCost::Infinite();
    return SearchCost{changes, 0.999999 * PlacementDistance(node.X_WO, X_goal, radius_)};
  };
  graph_->StartSearch(start, goal, std::move(heuristic), LengthWeight(returned));
}

// Half the checks or half the time to the deadline: early enough that the kFirst search, which
// needs far fewer of both, still finds a path within what is left.
bool RoadmapPlanner::PastFallbackPoint(const WorkBudget& budget, const QueryRun& run,
                                       std::size_t checks_now) {
  if (checks_now - run.checks0 >= budget.max_collision_checks / 2) return true;
  return budget.deadline &&
         std::chrono::steady_clock::now() >= run.t0 + (*budget.deadline - run.t0) / 2;
}

std::uint32_t RoadmapPlanner::FindComponent(std::uint32_t n) {
  while (component_[n] != n) n = component_[n] = component_[component_[n]];
  return n;
}

void RoadmapPlanner::BuildComponents() {
  component_.resize(graph_->nodes().size());
  std::iota(component_.begin(), component_.end(), 0u);
  for (const Edge& e : graph_->edges()) {
    if (e.state == CheckState::kBlocked || graph_->nodes()[e.a].state == CheckState::kBlocked ||
        graph_->nodes()[e.b].state == CheckState::kBlocked) {
      continue;
    }
    component_[FindComponent(e.a)] = FindComponent(e.b);
  }
  components_valid_ = true;
}

std::size_t RoadmapPlanner::NumComponents() const {
  std::vector<std::uint32_t> parent(graph_->nodes().size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const Edge& e : graph_->edges()) {
    if (e.state == CheckState::kBlocked) continue;
    parent[find(e.a)] = find(e.b);
  }
  std::size_t count = 0;
  for (std::uint32_t i = 0; i < graph_->nodes().size(); ++i) count += find(i) == i;
  return count;
}

// ---------------------------------------------------------------------------------------------
// Paths.

void RoadmapPlanner::AppendMotion(std::uint32_t from_def, const Pose& X_from,
                                  const std::vector<Pose>& via, const Pose& X_to, std::int64_t path,
                                  bool reverse, PlannedPath* out) const {
  std::vector<PathSegment> segments;
  const RoadmapDeformation& d = deformations_.at(from_def);
  Pose X0 = X_from;
  for (std::size_t leg = 0; leg <= via.size(); ++leg) {
    const Pose& X1 = leg < via.size() ? via[leg] : X_to;
    if (RigidMotionBound(X0, X1, d.radius) > 0.0) {
      PathSegment seg;
      seg.kind = PathSegment::Kind::kRigid;
      seg.states = {PathState{d.m, d.x, X0}, PathState{d.m, d.x, X1}};
      segments.push_back(std::move(seg));
    }
    X0 = X1;
  }
  if (path >= 0) {
    const DeformationPath& dp = deformations_.path(static_cast<std::uint32_t>(path));
    PathSegment seg;
    seg.kind = PathSegment::Kind::kDeformation;
    const std::size_t n = dp.x.size();
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = dp.a == from_def ? k : n - 1 - k;
      seg.states.push_back(PathState{dp.m[i], dp.x[i], X_to});
    }
    segments.push_back(std::move(seg));
  }
  if (reverse) {
    std::reverse(segments.begin(), segments.end());
    for (auto& s : segments) std::reverse(s.states.begin(), s.states.end());
  }
  for (auto& s : segments) out->segments.push_back(std::move(s));
}

std::optional<std::uint32_t> RoadmapPlanner::FindEdge(std::uint32_t a, std::uint32_t b) const {
  for (std::uint32_t e : graph_->nodes()[a].edges) {
    if ((graph_->edges()[e].a == a && graph_->edges()[e].b == b) ||
        (graph_->edges()[e].a == b && graph_->edges()[e].b == a))
      return e;
  }
  return std::nullopt;
}

// Shortens the node path greedily (from each node, the farthest later node that one valid local
// motion reaches, if that is shorter), then concatenates the local paths. A shortcut becomes a
// roadmap edge, so its check is cached and re-opened by a map change like any other.
PlannedPath RoadmapPlanner::BuildPath(std::uint32_t start,
                                      const std::vector<std::uint32_t>& edge_path,
                                      const CollisionChecker& checker, const WorkBudget& budget) {
  std::vector<std::uint32_t> seq{start};
  for (std::uint32_t e : edge_path) {
    seq.push_back(graph_->edges()[e].a == seq.back() ? graph_->edges()[e].b : graph_->edges()[e].a);
  }
  std::vector<double> prefix{0.0};
  for (std::uint32_t e : edge_path) prefix.push_back(prefix.back() + graph_->edges()[e].length);

  PlannedPath out;
  std::vector<std::uint32_t> kept{start};
  int attempts = 0;
  std::size_t i = 0;
  const std::size_t k = seq.size() - 1;
  while (i < k) {
    std::size_t next = i + 1;
    std::uint32_t via = edge_path[i];
    // Past the deadline the path is returned as found: shortening is optional work.
    for (std::size_t j = k;
         j >= i + 2 && attempts < options_.shortcut_attempts && !PastDeadline(budget); --j) {
      const std::uint32_t da = graph_->nodes()[seq[i]].deformation,
                          db = graph_->nodes()[seq[j]].deformation;
      const std::int64_t path = da == db ? -1 : PathBetween(da, db);
      if (da != db && (path < 0 || options_.rigid)) continue;
      std::optional<std::uint32_t> e = FindEdge(seq[i], seq[j]);
      const double length = e ? graph_->edges()[*e].length : EdgeLength(seq[i], seq[j], {}, path);
      if (length >= prefix[j] - prefix[i]) continue;
      ++attempts;
      if (!e) e = AddEdge(seq[i], seq[j], {}, path);
      if (CheckEdge(*e, checker) == Motion::kFree) {
        next = j;
        via = *e;
        break;
      }
    }
    // A free edge's deformation path may have been dropped to bound memory: walk it again.
    if (graph_->edges()[via].path >= 0) {
      deformations_.Prepare(static_cast<std::uint32_t>(graph_->edges()[via].path), solver_);
    }
    const Edge& edge = graph_->edges()[via];
    AppendMotion(graph_->nodes()[edge.a].deformation, graph_->nodes()[edge.a].X_WO, edge.via,
                 graph_->nodes()[edge.b].X_WO, edge.path, edge.a != seq[i], &out);
    out.length += edge.length;
    kept.push_back(seq[next]);
    i = next;
  }
  std::vector<std::uint32_t> defs;
  for (std::uint32_t n : kept) defs.push_back(graph_->nodes()[n].deformation);
  std::sort(defs.begin(), defs.end());
  out.distinct_deformations =
      static_cast<int>(std::unique(defs.begin(), defs.end()) - defs.begin());
  return out;
}

// ---------------------------------------------------------------------------------------------
// Queries and map changes.

void RoadmapPlanner::ResetAll() {
  local_->ForgetHalfChecks();
  graph_->ResetAll();
}

std::optional<std::uint32_t> RoadmapPlanner::FindNode(std::uint32_t d, const Pose& X_WO) const {
  if (d >= placement_index_.size()) return std::nullopt;
  std::vector<std::pair<std::uint32_t, double>> found;
  placement_index_[d]->Nearest(PlacementCoordinates(X_WO, radius_), 1, &found);
  if (found.empty() || !graph_->nodes()[found.front().first].X_WO.isApprox(X_WO, 1e-12))
    return std::nullopt;
  return found.front().first;
}

std::uint32_t RoadmapPlanner::QueryNode(std::uint32_t d, const Pose& X_WO) {
  std::vector<CellKey> cells = local_->CellsOf(deformations_.at(d).shape, X_WO);
  if (const std::optional<std::uint32_t> n = FindNode(d, X_WO)) {
    graph_->Settle(ItemId::Node(*n), Verdict::Free(std::move(cells)));
    return *n;
  }
  const std::uint32_t n = AddNode(d, X_WO);
  graph_->Settle(ItemId::Node(n), Verdict::Free(std::move(cells)));
  Connect(n);
  return n;
}

namespace {

std::string FormatPoint(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return out.str();
}

}  // namespace

// Why a query end the checker calls blocked is refused: what it comes nearest and how near, as
// the checker measures it (its clearance, unknown space).
RoadmapPlanner::EndCheck RoadmapPlanner::DescribeBlockedEnd(std::uint64_t key, const Shape& shape,
                                                            const Pose& X_WO,
                                                            const CollisionChecker& checker) const {
  const double clearance = checker.clearance();
  ObstacleProximity near;
  const double reach = clearance + checker.motion_step() + 2.0 * resolution_;
  if (!checker.MeasureProximity(key, shape, X_WO, reach, &near) ||
      near.kind == ObstacleProximity::Kind::kNone) {
    return {EndRefusal::kInCollision, "the object is in collision with the world there"};
  }
  EndCheck end;
  std::ostringstream why;
  const char* what = near.kind == ObstacleProximity::Kind::kUnknown    ? "the unobserved voxel"
                     : near.kind == ObstacleProximity::Kind::kOccupied ? "the occupied voxel"
                                                                       : "the obstacle";
  const std::string where = FormatPoint(near.p_W);
  if (near.kind == ObstacleProximity::Kind::kUnknown) {
    end.refusal = EndRefusal::kInUnknownSpace;
    why << "the object is in space the map does not know (unknown space counts as occupied): it "
        << (near.distance == 0.0 ? "reaches "
                                 : "comes within " + std::to_string(near.distance) + " m of ")
        << what << " centred at " << where << " m in W";
  } else if (near.distance == 0.0) {
    end.refusal = EndRefusal::kInCollision;
    why << "the object is in collision with the world there: it meets " << what << " centred at "
        << where << " m in W";
  } else if (near.distance < clearance) {
    end.refusal = EndRefusal::kTooClose;
    why << "the object comes " << near.distance << " m from " << what << " centred at " << where
        << " m in W, closer than the clearance of " << clearance << " m";
  } else {
    end.refusal = EndRefusal::kTooClose;
    why << "the object comes " << near.distance << " m from " << what << " centred at " << where
        << " m in W: less than the clearance of " << clearance << " m plus the check step of "
        << checker.motion_step() / 2 << " m that every planned motion keeps";
  }
  end.message = why.str();
  return end;
}

RoadmapPlanner::EndCheck RoadmapPlanner::CheckQueryEnd(const Eigen::VectorXd& m, const Pose& X_WO,
                                                       const CollisionChecker& checker,
                                                       std::uint32_t* deformation) {
  const ElasticModel& model = library_.model();
  const auto& params = model.constraint_parameters();
  std::ostringstream why;
  if (m.size() != model.num_constraints()) {
    why << "has " << m.size() << " constraint values; the " << model.type() << " takes "
        << model.num_constraints();
    return {EndRefusal::kWrongSize, why.str()};
  }
  for (int i = 0; i < m.size(); ++i) {
    if (!std::isfinite(m[i]) || m[i] < params[i].min || m[i] > params[i].max) {
      why << "constraint '" << params[i].name << "' = " << m[i] << " " << params[i].unit
          << " is beyond its range [" << params[i].min << ", " << params[i].max << "]";
      return {EndRefusal::kOutOfRange, why.str()};
    }
  }
  if (!X_WO.matrix().allFinite()) {
    return {EndRefusal::kNonFinitePose, "the object pose is not finite"};
  }
  auto place = [&](std::uint32_t d) -> EndCheck {
    const RoadmapDeformation& def = deformations_.at(d);
    switch (local_->Check(def.shape_key, def.shape, X_WO, checker).placed) {
      case Placement::kOutside:
        return {EndRefusal::kOutsideWorkspace, "the object leaves the workspace bounds there"};
      case Placement::kCollides:
        return DescribeBlockedEnd(def.shape_key, def.shape, X_WO, checker);
      case Placement::kFree:
        break;
    }
    *deformation = d;
    return {};
  };
  // The same m as a library deformation or an earlier query's: the warm solve below would return
  // that equilibrium again (it starts from it), already known stable and admissible.
  const std::uint32_t nearest = deformations_.NearestLibraryByConstraint(m, 1).front();
  if (deformations_.at(nearest).m == m) return place(nearest);
  for (std::uint32_t i = static_cast<std::uint32_t>(deformations_.num_library());
       i < deformations_.size(); ++i) {
    if (deformations_.at(i).m == m) return place(i);
  }
  EquilibriumResult r = end_solver_.Solve(m, deformations_.at(nearest).x);
  if (!r.converged()) r = solver_.SolveCold(m);
  if (!r.converged()) {
    return {EndRefusal::kNoEquilibrium, "no equilibrium found for these constraint values"};
  }
  if (!r.stable) {
    return {EndRefusal::kUnstable,
            "its equilibrium is unstable (the Hessian is not positive definite)"};
  }
  if (!r.admissible()) {
    why << "its equilibrium is beyond the elastic limit (largest |e| " << r.strains.max_stretch
        << " against " << r.strains.stretch_limit << ", largest curvature "
        << r.strains.max_curvature << " 1/m against " << r.strains.curvature_limit << ")";
    return {EndRefusal::kBeyondElasticLimit, why.str()};
  }
  return place(deformations_.AddQueryDeformation(m, r.x));
}

void RoadmapPlanner::QueryRun::Stage(PlanStage& stage, std::size_t checks_now) {
  const auto now = std::chrono::steady_clock::now();
  stage.seconds += std::chrono::duration<double>(now - stage_t0).count();
  stage.checks += checks_now - stage_checks0;
  ++stage.runs;
  stage_t0 = now;
  stage_checks0 = checks_now;
}

void RoadmapPlanner::BeginQuery(const CollisionChecker& checker, QueryRun* run) {
  DEFORMD_REQUIRE(
      !(std::abs(checker.resolution() - resolution_) > 1e-9 * std::max(1.0, resolution_)),
      "the map's resolution differs from the roadmap's");
  if (checker.version() != map_version_) {
    ResetAll();
    map_version_ = checker.version();
  }
  ++queries_;
  run->checks0 = local_->counts().checks;
  run->map_checks0 = local_->counts().map_checks;
  query_edge_checks_ = 0;
  query_nodes_added_ = query_edges_added_ = query_evicted_ = 0;
  // Partial progress holds for one query's map only.
  for (std::uint32_t e : partly_checked_) {
    if (e < graph_->edges().size()) graph_->SetVerified(e, 0);
  }
  partly_checked_.clear();
  run->stage_t0 = std::chrono::steady_clock::now();
  run->stage_checks0 = local_->counts().checks;
}

PlanResult RoadmapPlanner::FinishQuery(PlanStatus status, std::string message,
                                       const PlanQuery& query, QueryRun* run) {
  // Growth ends within the bounds: a round may pass them by its own size.
  if (query_nodes_added_ > 0 || query_evicted_ > 0) {
    query_evicted_ += EnforceLimits(query.budget.max_nodes, query.budget.max_memory_bytes);
  }
  PlanResult& result = run->result;
  result.status = status;
  result.message = std::move(message);
  result.stats.nodes = graph_->nodes().size();
  result.stats.edges = graph_->edges().size();
  result.stats.collision_checks = local_->counts().checks - run->checks0;
  result.stats.map_checks = local_->counts().map_checks - run->map_checks0;
  result.stats.edges_checked = query_edge_checks_;
  result.stats.nodes_evicted = query_evicted_;
  result.stats.distinct_deformations = result.path.distinct_deformations;
  result.stats.path_length = result.path.length;
  result.stats.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run->t0).count();
  return result;
}

PlanResult RoadmapPlanner::FailQuery(BudgetLimit limit, const PlanQuery& query, QueryRun* run) {
  std::string message = BudgetMessage(limit, query.budget, run->checks0);
  run->result.exhausted = limit;
  run->result.stats.nodes_added = query_nodes_added_;
  run->result.stats.edges_added = query_edges_added_;
  // The nodes this query's ends added go again, unless a found path used them before.
  const std::vector<std::uint32_t>& keep = run->keep;
  std::vector<char> remove(graph_->nodes().size(), 0);
  for (std::size_t i = 2; i < keep.size(); ++i) {
    if (keep[i] < remove.size() && graph_->nodes()[keep[i]].served == 0) remove[keep[i]] = 1;
  }
  if (std::find(remove.begin(), remove.end(), 1) != remove.end()) RemoveNodes(remove, nullptr);
  return FinishQuery(PlanStatus::kNoPath, std::move(message), query, run);
}

RoadmapPlanner::EndDeformations RoadmapPlanner::ChooseEndDeformations(
    const PlanQuery& query, const CollisionChecker& checker) {
  EndDeformations ends;
  EndCheck end = CheckQueryEnd(query.start_m, query.start_X_WO, checker, &ends.start);
  if (end.refusal != EndRefusal::kNone) {
    ends.stop = PlanStatus::kInvalidStart;
    ends.refusal = end.refusal;
    ends.message = "start " + end.message;
    return ends;
  }
  end = CheckQueryEnd(query.goal_m, query.goal_X_WO, checker, &ends.goal);
  if (end.refusal != EndRefusal::kNone) {
    ends.stop = PlanStatus::kInvalidGoal;
    ends.refusal = end.refusal;
    ends.message = "goal " + end.message;
    return ends;
  }
  if (options_.rigid) {
    rigid_deformation_ = ends.start;
    if (ends.goal != ends.start) {
      if (DeformationDistance(deformations_.at(ends.start).shape,
                              deformations_.at(ends.goal).shape) > check_step_) {
        ends.stop = PlanStatus::kNoPath;
        ends.message =
            "the goal's deformation differs from the start's and the object is held rigid";
        return ends;
      }
      ends.goal = ends.start;
    }
    return ends;
  }
  for (std::uint32_t q : {ends.start, ends.goal}) {
    if (q < deformations_.num_library()) continue;  // joined to the library by its own paths.
    // Joined lazily: a join's continuation is walked when the search first proposes an edge
    // along it (LocalPlanner::CheckMotion), so the query's deadline and budget govern that work.
    for (std::uint32_t e : deformations_.NearestLibraryByConstraint(
             deformations_.at(q).m, static_cast<std::size_t>(options_.query_connections))) {
      deformations_.AddQueryJoin(q, e);
    }
  }
  return ends;
}

// The query's nodes, and nodes of the library deformations they are joined to at the same
// placements (a pure deformation step away); an earlier query's nodes there are reused.
std::uint32_t RoadmapPlanner::AddQueryEnd(std::uint32_t d, const Pose& X,
                                          const CollisionChecker& checker) {
  const std::uint32_t n = QueryNode(d, X);
  if (options_.rigid) return n;
  const std::vector<std::uint32_t> paths = deformations_.at(d).paths;
  for (std::uint32_t p : paths) {
    const std::uint32_t e = deformations_.Other(p, d);
    // A node already there is checked as any node is; a new one only when free there.
    if (const std::optional<std::uint32_t> known = FindNode(e, X)) {
      CheckNode(*known, checker);
      continue;
    }
    const RoadmapDeformation& def = deformations_.at(e);
    if (local_->Check(def.shape_key, def.shape, X, checker).placed != Placement::kFree) continue;
    QueryNode(e, X);
  }
  return n;
}

void RoadmapPlanner::AddQueryEnds(const PlanQuery& query, const CollisionChecker& checker,
                                  std::uint32_t ds, std::uint32_t dg, QueryRun* run) {
  for (const Pose* X : {&query.start_X_WO, &query.goal_X_WO}) {
    recent_ends_.push_back(X->translation());
  }
  if (recent_ends_.size() > kRecentEnds) {
    recent_ends_.erase(recent_ends_.begin(),
                       recent_ends_.end() - static_cast<std::ptrdiff_t>(kRecentEnds));
  }
  const auto ends_from = static_cast<std::uint32_t>(graph_->nodes().size());
  const std::uint32_t start = AddQueryEnd(ds, query.start_X_WO, checker);
  const std::uint32_t goal = AddQueryEnd(dg, query.goal_X_WO, checker);
  if (!FindEdge(start, goal) && (dg == ds || PathBetween(ds, dg) >= 0)) {
    AddEdge(start, goal, {}, ds == dg ? -1 : PathBetween(ds, dg));
  }
  // What eviction must keep: start, goal, then the nodes this query's ends added (which a failed
  // query removes again).
  run->keep = {start, goal};
  for (auto n = ends_from; n < graph_->nodes().size(); ++n) run->keep.push_back(n);
  // The growth counts from here: the ends are not the query's growth.
  query_nodes_added_ = query_edges_added_ = 0;
}

BudgetLimit RoadmapPlanner::GrowUntilJoined(const PlanQuery& query, const CollisionChecker& checker,
                                            QueryRun* run) {
  BudgetLimit limit = GrowthLimit(query.budget, run->checks0);
  if (limit == BudgetLimit::kNone || limit == BudgetLimit::kRoadmapCap) {
    // At the cap (or the memory bound): evict what served least, then grow.
    const std::size_t evicted = query_evicted_;
    if (!MakeRoom(query.budget, &run->keep)) return BudgetLimit::kRoadmapCap;
    if (query_evicted_ != evicted) ResetSearch(run->keep[0], run->keep[1], run->result.returned);
    limit = GrowthLimit(query.budget, run->checks0);
  }
  if (limit != BudgetLimit::kNone) return limit;
  BuildComponents();
  do {
    ++run->result.stats.growth_rounds;
    Grow(checker, query.budget, run->checks0);
    run->Stage(run->result.stats.growth, local_->counts().checks);
  } while (components_valid_ && FindComponent(run->keep[0]) != FindComponent(run->keep[1]) &&
           !OutOfWork(query.budget, run->checks0));
  components_valid_ = false;
  return BudgetLimit::kNone;
}

RoadmapPlanner::Proposal RoadmapPlanner::CheckProposedPath(
    const std::vector<std::uint32_t>& edge_path, const CollisionChecker& checker,
    const WorkBudget& budget, QueryRun* run) {
  bool ok = true;
  std::uint32_t at = run->keep[0];
  for (std::uint32_t e : edge_path) {
    at = graph_->edges()[e].a == at ? graph_->edges()[e].b : graph_->edges()[e].a;
    if (!CheckNode(at, checker)) ok = false;
  }
  run->Stage(run->result.stats.node_checks, local_->counts().checks);
  // Coarse to fine over the whole path: every edge's first configuration (its midpoint), then
  // its first 3, 7, ...; a level that finds blocked edges sends the search back with all of
  // them. Within a level, from both ends inwards: collisions near the query's ends show first.
  // An edge's check can walk a deformation path (equilibria): the deadline is asked before each.
  bool late = false;
  for (std::size_t level = 1; ok && !late; level = 2 * level + 1) {
    bool pending = false;
    for (std::size_t i = 0; i < edge_path.size() && !late; ++i) {
      if (PastDeadline(budget)) {
        late = true;
        ok = false;
        break;
      }
      const std::size_t j = i % 2 == 0 ? i / 2 : edge_path.size() - 1 - i / 2;
      const Motion m = CheckEdge(edge_path[j], checker, level);
      if (m == Motion::kBlocked) ok = false;
      if (m == Motion::kPending) pending = true;
    }
    if (!pending) break;
  }
  run->Stage(run->result.stats.edge_checks, local_->counts().checks);
  return late ? Proposal::kLate : ok ? Proposal::kFree : Proposal::kBlocked;
}

PlanResult RoadmapPlanner::Plan(const PlanQuery& query, const CollisionChecker& checker) {
  QueryRun run;
  run.t0 = std::chrono::steady_clock::now();
  BeginQuery(checker, &run);
  EndDeformations ends = ChooseEndDeformations(query, checker);
  if (ends.stop) {
    run.result.refusal = ends.refusal;
    return FinishQuery(*ends.stop, std::move(ends.message), query, &run);
  }
  AddQueryEnds(query, checker, ends.start, ends.goal, &run);
  run.Stage(run.result.stats.query_ends, local_->counts().checks);

  // Lazy PRM: search, check only the proposed path's unchecked nodes and edges, repeat; grow when
  // the roadmap holds no candidate path. Eviction renumbers nodes: start and goal are keep[0, 1].
  components_valid_ = false;
  run.result.returned =
      query.quality == PathQuality::kFirst ? ReturnedPath::kFirst : ReturnedPath::kBest;
  ResetSearch(run.keep[0], run.keep[1], run.result.returned);
  while (true) {
    if (run.result.returned == ReturnedPath::kBest &&
        PastFallbackPoint(query.budget, run, local_->counts().checks)) {
      // The best is not proven by the fallback point: search on for a first path instead.
      run.result.returned = ReturnedPath::kBestByDeadline;
      ResetSearch(run.keep[0], run.keep[1], run.result.returned);
    }
    const auto edge_path = graph_->ShortestPath();
    run.Stage(run.result.stats.search, local_->counts().checks);
    if (!edge_path) {
      const BudgetLimit limit = GrowUntilJoined(query, checker, &run);
      if (limit != BudgetLimit::kNone) return FailQuery(limit, query, &run);
      continue;
    }
    const Proposal proposal = CheckProposedPath(*edge_path, checker, query.budget, &run);
    if (proposal == Proposal::kFree) {
      // The nodes a found path used are what eviction keeps longest.
      std::uint32_t on = run.keep[0];
      graph_->MarkServed(on, queries_);
      for (std::uint32_t e : *edge_path) {
        on = graph_->edges()[e].a == on ? graph_->edges()[e].b : graph_->edges()[e].a;
        graph_->MarkServed(on, queries_);
      }
      run.result.length_bound = LengthWeight(run.result.returned);
      run.result.path = BuildPath(run.keep[0], *edge_path, checker, query.budget);
      run.Stage(run.result.stats.shortcut, local_->counts().checks);
      run.result.stats.nodes_added = query_nodes_added_;
      run.result.stats.edges_added = query_edges_added_;
      return FinishQuery(PlanStatus::kSolved, "solved", query, &run);
    }
    // A blocked proposal sends the search back: only the deadline and the checks end it here
    // (a roadmap at its cap may still hold a path).
    if (proposal == Proposal::kLate) return FailQuery(BudgetLimit::kDeadline, query, &run);
    const BudgetLimit limit = SearchLimit(query.budget, run.checks0);
    if (limit != BudgetLimit::kNone) return FailQuery(limit, query, &run);
  }
}

}  // namespace deformd::planner
