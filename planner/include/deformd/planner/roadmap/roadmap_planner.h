// The roadmap planner of §4.3 over a deformation library, made lazy (Bohlin & Kavraki, Lazy PRM)
// and incremental (DESIGN.md §5): nodes (deformation, X_WO), edges checked only when a search
// proposes them, results cached against the map version, and each checked node and edge indexed
// by the workspace cells it sweeps so a changed region re-opens exactly what it touches.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/equilibrium_solver.h"
#include "deformd/planner/roadmap/cell_index.h"
#include "deformd/planner/roadmap/deformation_set.h"
#include "deformd/planner/roadmap/item_id.h"
#include "deformd/planner/roadmap/lifelong_search.h"
#include "deformd/planner/roadmap/planned_path.h"
#include "deformd/planner/roadmap/roadmap_graph.h"
#include "deformd/planner/world.h"

namespace deformd::planner {

class LocalPlanner;
struct MotionConfig;

// Where placements may be: every surface point stays inside `workspace`; node generation draws
// O's origin uniformly in `origin` (or, when `origin_boxes` is given, uniformly in their union:
// a box with probability proportional to its volume) and roll-pitch-yaw uniformly in
// [rpy_min, rpy_max] (rad).
struct PlacementBounds {
  Box3 workspace;
  Box3 origin;                     // the box of origins; with origin_boxes, the one covering them.
  std::vector<Box3> origin_boxes;  // several boxes of origins (e.g. a corridor and a room).
  Eigen::Vector3d rpy_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy_max = Eigen::Vector3d::Zero();

  // Origins in the union of `boxes`; `origin` becomes the box covering them.
  void SetOriginBoxes(std::vector<Box3> boxes);
  // The boxes origins are drawn in: origin_boxes, or `origin` alone.
  std::vector<Box3> OriginBoxes() const;
  // True when `p` (W) is in any of OriginBoxes().
  bool ContainsOrigin(const Eigen::Vector3d& p) const;
  // An origin drawn uniformly in the union of OriginBoxes() (boxes that overlap weigh their
  // common part twice); boxes of no volume (points, planes) are drawn alike when all are so.
  // One box draws exactly as Box3's min + u · (max - min) per axis, three uniform draws.
  Eigen::Vector3d SampleOrigin(std::mt19937_64& rng) const;
};

struct RoadmapOptions {
  int placements_per_deformation = 200;  // N (§4.3 node generation).
  int neighbors = 40;                    // K nearest by d = d_d + d_r.
  int enhancement_nodes = 100;           // M random-walk nodes per round.
  int walk_reflections = 10;             // at most this many reflections per walk.
  int walk_steps = 100;                  // at most this many steps per leg of a walk.
  double check_step = 0.0;     // m, largest surface move between two collision checks; 0 = res / 2.
  double cell_size = 0.0;      // m, spatial hash cell; 0 = max(4 · resolution, 0.02).
  int query_connections = 4;   // library deformations a start/goal deformation is joined to.
  int shortcut_attempts = 60;  // local-planner checks spent on shortening a found path.
  bool rigid = false;          // hold the object to the start deformation: no deformation at all.
};

// How much work one query may spend before it answers kNoPath, and how much the roadmap may hold.
// Work, not time, so results repeat. A request grows the roadmap by at most max_new_nodes nodes
// and max_new_edges edges; at max_nodes (or max_memory_bytes) growth first evicts what served
// least (nodes no found path used, far from recent queries), so no failed request can leave the
// roadmap unable to answer a query it answered before.
struct WorkBudget {
  std::size_t max_collision_checks = 200000;  // this query's checks.
  std::size_t max_nodes = 100000;             // the roadmap's cap.
  // What one query's growth may add: a fifth of the cap, enough for the first query of a cold
  // roadmap through the shipped scenarios' narrow passages under their clearance.
  std::size_t max_new_nodes = 20000;
  std::size_t max_new_edges = 500000;
  std::size_t max_memory_bytes = 0;  // MemoryEstimate().total() cap; 0: none.
  std::optional<std::chrono::steady_clock::time_point> deadline;  // optional wall-clock bound too.
  // When set and true, the query ends at its next deadline check, as if the deadline passed.
  const std::atomic<bool>* cancelled = nullptr;
};

// The bound of WorkBudget that stopped a query that found no path.
enum class BudgetLimit {
  kNone,
  kDeadline,         // WorkBudget::deadline passed.
  kNodeBudget,       // the query's growth added max_new_nodes nodes.
  kEdgeBudget,       // the query's growth added max_new_edges edges.
  kRoadmapCap,       // max_nodes or max_memory_bytes reached with nothing left to evict.
  kCollisionChecks,  // the query spent max_collision_checks checks.
};
const char* ToString(BudgetLimit limit);

// What a roadmap holds, in bytes (estimates, allocator overhead included).
struct RoadmapMemory {
  std::size_t nodes = 0;      // nodes, their edge lists and the placement index.
  std::size_t edges = 0;      // edges and their via placements.
  std::size_t cells = 0;      // the cell index.
  std::size_t witnesses = 0;  // witnesses of blocked items.
  std::size_t search = 0;     // the search graph and its state.
  std::size_t caches = 0;     // deformation states, shapes and walked paths; half checks.
  std::size_t total() const { return nodes + edges + cells + witnesses + search + caches; }
};

// What a query asks of its path. "Best" means the cheapest path of the roadmap as grown so far,
// over its nodes and edges not known to be blocked, in (changes, length) order: the fewest edges
// that change deformation (§4.3), then the shortest length (the sum of the edges' d = d_d + d_r);
// not the cheapest path the object has, which a denser roadmap may hold. The found path is then
// shortened, which lowers neither its changes nor its length.
enum class PathQuality {
  // The best. When it is not proven by the fallback point (half the collision checks of the
  // budget or half the time to its deadline, whichever comes first), the query searches on as
  // kFirst does, so that a path is still found by the deadline (ReturnedPath::kBestByDeadline).
  kBest,
  // The first valid path, for the least latency: the search's length bound is inflated by
  // kFirstLengthWeight (weighted A*), so the path has the fewest changes of the roadmap and a
  // length at most that factor times the shortest with as few.
  kFirst,
};
const char* ToString(PathQuality quality);

// The factor by which a kFirst search may exceed the shortest length (PlanResult::length_bound);
// docs/benchmarks.md shows what it buys against the best.
inline constexpr double kFirstLengthWeight = 3.0;

struct PlanQuery {
  Eigen::VectorXd start_m;  // constraint values.
  Pose start_X_WO = Pose::Identity();
  Eigen::VectorXd goal_m;
  Pose goal_X_WO = Pose::Identity();
  WorkBudget budget;
  PathQuality quality = PathQuality::kBest;
};

// What a solved query's path is, against the best of the roadmap when it was found (PathQuality).
enum class ReturnedPath {
  kBest,            // proven the best.
  kFirst,           // the first valid path a kFirst query found; within PlanResult::length_bound.
  kBestByDeadline,  // a kBest query past its fallback point: the best found, within the bound.
};
const char* ToString(ReturnedPath returned);

enum class PlanStatus {
  kSolved,
  kNoPath,        // the budget ran out; the growth so far is kept.
  kInvalidStart,  // message says why: in collision, unstable, beyond the elastic limit, ...
  kInvalidGoal,
};
const char* ToString(PlanStatus status);

// Why a query end (start or goal) is refused: PlanResult::refusal of kInvalidStart and
// kInvalidGoal, whose message says it in words and numbers.
enum class EndRefusal {
  kNone,
  kWrongSize,           // not one constraint value per constraint of the model.
  kOutOfRange,          // a constraint value beyond its range (or not finite).
  kNonFinitePose,       // the object pose X_WO holds a value that is not finite.
  kNoEquilibrium,       // no equilibrium found for the constraint values.
  kUnstable,            // the equilibrium is unstable (Definition 3).
  kBeyondElasticLimit,  // the equilibrium is beyond the elastic limit (Definition 4).
  kOutsideWorkspace,    // a surface point leaves the workspace bounds.
  kInCollision,         // the object meets an obstacle or an occupied voxel.
  kInUnknownSpace,      // the object reaches space the map does not know (counted occupied).
  kTooClose,            // the object keeps less than the clearance (plus the check step).
};
const char* ToString(EndRefusal refusal);

// Where one query's work went: collision checks and wall-clock seconds per stage.
struct PlanStage {
  std::size_t runs = 0;  // how many times the stage ran.
  std::size_t checks = 0;
  double seconds = 0.0;
};

struct PlanStats {
  std::size_t nodes = 0, edges = 0;  // the roadmap's after the query (NumComponents: its parts).
  std::size_t collision_checks = 0;  // this query's, as the work budget counts them.
  std::size_t map_checks = 0;        // this query's CollisionChecker::InCollision calls.
  std::size_t edges_checked = 0;     // this query's local-planner runs on roadmap edges.
  std::size_t growth_rounds = 0;     // this query's node generation + enhancement rounds.
  std::size_t nodes_added = 0, edges_added = 0;  // by this query's growth.
  std::size_t nodes_evicted = 0;                 // by this query, to make room.
  int distinct_deformations = 0;
  double path_length = 0.0;
  double seconds = 0.0;
  PlanStage query_ends;   // start and goal: equilibria, continuations to the library, their nodes.
  PlanStage growth;       // node generation and enhancement (§4.3), connection included.
  PlanStage search;       // shortest-path searches (no checks).
  PlanStage node_checks;  // lazy checks of the proposed paths' nodes.
  PlanStage edge_checks;  // lazy checks of the proposed paths' edges (local planner runs).
  PlanStage shortcut;     // shortening the found path and assembling it.
};

struct PlanResult {
  PlanStatus status = PlanStatus::kNoPath;
  // kNoPath: which bound of the budget stopped it (the message says it with numbers).
  BudgetLimit exhausted = BudgetLimit::kNone;
  // kInvalidStart, kInvalidGoal: why that end is refused (the message says it with numbers).
  EndRefusal refusal = EndRefusal::kNone;
  std::string message;
  PlannedPath path;
  // kSolved: what the path is, and a proven bound: its changes are the fewest of the roadmap and
  // its length at most length_bound times the shortest path of the roadmap with as few (1: the
  // best). Both are against the roadmap as grown when the path was found, before its shortcuts.
  ReturnedPath returned = ReturnedPath::kBest;
  double length_bound = 1.0;
  PlanStats stats;
  bool solved() const { return status == PlanStatus::kSolved; }
};

// What a changed region re-opened.
struct ChangeReport {
  std::size_t nodes_marked = 0;
  std::size_t edges_marked = 0;
  // Given the new map's checker: items the change could have overturned whose state ApplyChange
  // decided against the new map instead of re-opening them (free or blocked now), and the
  // configurations it checked for that.
  std::size_t nodes_resolved = 0;
  std::size_t edges_resolved = 0;
  std::size_t checks = 0;
  bool full_reset = false;  // the region did not start at the roadmap's map version.
};

class RoadmapPlanner {
 public:
  // The graph's types, by their names of old.
  using CheckState = RoadmapGraph::CheckState;
  using Node = RoadmapGraph::Node;
  using Edge = RoadmapGraph::Edge;

  // The roadmap of one map (leaf size `map_resolution`, m) for one library, which must outlive it.
  // @throws std::invalid_argument on bad options, bounds or resolution, with the reason.
  RoadmapPlanner(const DeformationLibrary& library, const PlacementBounds& bounds,
                 const RoadmapOptions& options, double map_resolution, std::uint64_t seed);
  ~RoadmapPlanner();
  RoadmapPlanner(const RoadmapPlanner&) = delete;
  RoadmapPlanner& operator=(const RoadmapPlanner&) = delete;

  // Answers one query in the world of `checker`. When the checker's map version differs from the
  // roadmap's and no ApplyChange bridged it, every cached check is dropped first.
  // @throws std::invalid_argument when the checker's resolution is not the roadmap's.
  PlanResult Plan(const PlanQuery& query, const CollisionChecker& checker);

  // Re-opens the nodes and edges whose check the change may have overturned: for a sided region,
  // a free item when a filled voxel meets one of its configurations (each triangle's box grown by
  // a check step, at the map's resolution), a blocked item when the region frees part of the
  // witness of the collision that blocked it (or, without a witness, meets its cells); for a
  // region without sides, every item whose recorded cells meet a box. A region that does not
  // start at the roadmap's map version re-opens everything.
  ChangeReport ApplyChange(const ChangedRegion& region);
  // ApplyChange, resolving what it can against `now`, the new map's checker, instead of re-opening
  // it: a free item a filled voxel meets is checked against the filled part of the map only (the
  // rest cannot block what was free; CollisionChecker::FilledPart) and stays free or becomes
  // blocked; a re-opened node is checked again, and a re-opened edge's last colliding
  // configuration, which blocks it again when it still collides. What stays unsure re-opens.
  // @throws std::invalid_argument when `now` answers for another map version than the region's
  // end or another resolution than the roadmap's.
  ChangeReport ApplyChange(const ChangedRegion& region, const CollisionChecker& now);

  // What checking node (edge = false) or edge i from nothing in `checker`'s world says: kBlocked
  // when a configuration of it collides or leaves the workspace (or its deformation path cannot
  // be walked), else kFree. The roadmap's states, cells and counts stay as they are (a deformation
  // path may be walked). The reference a repaired state must match.
  // @throws std::out_of_range when there is no such node or edge.
  CheckState CheckFromScratch(bool edge, std::uint32_t i, const CollisionChecker& checker);

  std::size_t num_nodes() const { return graph_->num_nodes(); }
  std::size_t num_edges() const { return graph_->num_edges(); }
  // Connected parts over edges not known to be blocked: O(nodes + edges), so a query does not
  // count them (PlanStats); ask after it.
  std::size_t NumComponents() const;
  std::uint64_t map_version() const { return map_version_; }
  std::size_t total_collision_checks() const;
  // Nodes, edges, their states, cells and witnesses.
  const RoadmapGraph& graph() const { return *graph_; }
  const std::vector<Node>& nodes() const { return graph_->nodes(); }
  const std::vector<Edge>& edges() const { return graph_->edges(); }
  const DeformationSet& deformations() const { return deformations_; }
  const PlacementBounds& bounds() const { return bounds_; }
  const RoadmapOptions& options() const { return options_; }
  double check_step() const { return check_step_; }
  const CellIndex& cells() const { return graph_->cells(); }

  // Workspace roadmaps (workspace_roadmap.h): one growth round of §4.3 (node generation and
  // enhancement) outside any query, in `checker`'s world, within `budget`'s bounds (the roadmap's
  // cap, checks, deadline); false when a bound stopped it. Nodes are added unchecked.
  bool GrowRound(const CollisionChecker& checker, const WorkBudget& budget);
  // Checks every unchecked node and edge in `checker`'s world, so that each holds its state and
  // its cells (a workspace roadmap's items all do). @returns how many it checked.
  std::size_t SettleUnchecked(const CollisionChecker& checker);

  // What the roadmap holds now, in bytes. O(nodes + edges + cells).
  RoadmapMemory MemoryEstimate() const;
  // Evicts what served least until the roadmap holds at most `max_nodes` nodes and, when
  // max_memory_bytes > 0, at most that many bytes (as MemoryEstimate counts them); call before
  // Save so that the file loads within the cap. @returns the nodes evicted.
  std::size_t EnforceLimits(std::size_t max_nodes, std::size_t max_memory_bytes);

  // Writes nodes, edges, their check states and cells, the query deformations, the map version
  // and `map` (the encoded map the checks hold for, with its hash) to `path` safely (temporary
  // file, checksum, rename): roadmap and map are one file. @throws std::runtime_error naming the
  // cause.
  void Save(const std::string& path, std::string_view map = {}) const;
  // Loads a roadmap saved for the same library and bounds, and into *map (when given) the map
  // saved with it (empty for a file without one). @throws std::runtime_error when the file is
  // truncated, corrupt, of another format version, for another library, or when its map does not
  // match the hash saved with it.
  static std::unique_ptr<RoadmapPlanner> Load(const std::string& path,
                                              const DeformationLibrary& library,
                                              const PlacementBounds& bounds,
                                              const RoadmapOptions& options,
                                              std::string* map = nullptr);
  // The same from the bytes of a roadmap file; `path` only names the source in messages.
  static std::unique_ptr<RoadmapPlanner> Parse(std::string_view bytes, const std::string& path,
                                               const DeformationLibrary& library,
                                               const PlacementBounds& bounds,
                                               const RoadmapOptions& options,
                                               std::string* map = nullptr);

  double map_resolution() const { return resolution_; }
  std::uint64_t seed() const { return seed_; }

 private:
  class PlacementIndex;

  // Drops every cached check: the half checks, and every item's state (RoadmapGraph::ResetAll).
  void ResetAll();
  // A query end's refusal and its message (kNone and no message: accepted).
  struct EndCheck {
    EndRefusal refusal = EndRefusal::kNone;
    std::string message;
  };
  EndCheck DescribeBlockedEnd(std::uint64_t key, const Shape& shape, const Pose& X_WO,
                              const CollisionChecker& checker) const;
  // Accepts a query end (its deformation in *deformation) or says why not.
  EndCheck CheckQueryEnd(const Eigen::VectorXd& m, const Pose& X_WO,
                         const CollisionChecker& checker, std::uint32_t* deformation);
  static constexpr std::uint32_t kNoHit = RoadmapGraph::kNoHit;
  using Verdict = RoadmapGraph::Verdict;
  // Map-change repair (roadmap_repair.cc): whether the free item `item` (a node or an edge) has a
  // configuration whose cells, at the grid's finer resolution, meet a voxel of `filled`.
  class FilledGrid;
  bool FreeItemMeets(ItemId item, const FilledGrid& filled);
  ChangeReport ApplyChangeWith(const ChangedRegion& region, const CollisionChecker* now);
  // ApplyChangeWith's steps for a sided region: free items a filled voxel may meet (re-opened,
  // or resolved against `now`'s filled part); blocked items whose witness the region frees
  // (re-opened, and returned); those re-checked against `now` where one check may decide them.
  void RepairFilled(const ChangedRegion& region, const CollisionChecker* now, ChangeReport* report);
  std::vector<ItemId> RepairFreed(const ChangedRegion& region, ChangeReport* report);
  void RecheckUnblocked(const std::vector<ItemId>& unblocked, const CollisionChecker& now,
                        ChangeReport* report);
  // Re-opens `item` and counts it in *report.
  void ReopenForRepair(ItemId item, ChangeReport* report);
  // The configurations of `item` (a node: its one), nullptr when an edge's deformation path is
  // not at hand (not walked in this process). Valid until the local planner's next motion.
  const std::vector<MotionConfig>* ItemMotion(ItemId item);
  enum class Resolved { kFree, kBlocked, kUnsure };
  // A free item against the filled part of the new map: kBlocked (state, cells, witness and hit
  // set) when a configuration that may meet a `filled` box (in W; `grid`: their voxels) collides
  // in `part()` (made when first called). *checks counts the configurations checked.
  Resolved ResolveFree(ItemId item, const std::vector<Box3>& filled, const FilledGrid& grid,
                       const std::function<const CollisionChecker&()>& part, std::size_t* checks);
  // Marks `item` blocked by its configuration number `config`, `c`, whose check just collided
  // with `witness`.
  void MarkBlocked(ItemId item, const MotionConfig& c, std::size_t config, const Box3& witness);
  bool ConfigurationMeets(const Shape& shape, const Pose& X_WO, const FilledGrid& filled) const;
  bool CheckNode(std::uint32_t n, const CollisionChecker& checker);
  // Whether growth checks its placements as it adds them (see Grow).
  bool CheckPlacementsEagerly() const;
  enum class Motion { kFree, kBlocked, kPending };
  // Checks edge e's configurations up to the first `limit` of its coarse-to-fine order (all of
  // them by default); kPending when those are free and more remain.
  Motion CheckEdge(std::uint32_t e, const CollisionChecker& checker,
                   std::size_t limit = std::numeric_limits<std::size_t>::max());
  // The node of deformation d placed exactly at X_WO, if the roadmap has one.
  std::optional<std::uint32_t> FindNode(std::uint32_t d, const Pose& X_WO) const;
  // The edge joining nodes a and b (either way), if any.
  std::optional<std::uint32_t> FindEdge(std::uint32_t a, std::uint32_t b) const;
  // A query's end at deformation d and X_WO (checked free): an existing node or a new, connected
  // one.
  std::uint32_t QueryNode(std::uint32_t d, const Pose& X_WO);
  void AppendMotion(std::uint32_t from_def, const Pose& X_from, const std::vector<Pose>& via,
                    const Pose& X_to, std::int64_t path, bool reverse, PlannedPath* out) const;
  // A new unchecked node; `prepaid`: the query whose growth counted its first check (0: none).
  std::uint32_t AddNode(std::uint32_t deformation, const Pose& X_WO, std::uint32_t prepaid = 0);
  std::uint32_t AddEdge(std::uint32_t a, std::uint32_t b, std::vector<Pose> via, std::int64_t path);
  void Connect(std::uint32_t n);
  bool Grow(const CollisionChecker& checker, const WorkBudget& budget, std::size_t checks_at_start);
  void RandomWalk(std::uint32_t from, const CollisionChecker& checker);
  // Plan's steps. One Plan call's bookkeeping: its clocks and check counts, its result so far,
  // and the nodes eviction must keep (start, goal, then what the query's ends added).
  struct QueryRun {
    std::chrono::steady_clock::time_point t0, stage_t0;
    std::size_t checks0 = 0, map_checks0 = 0, stage_checks0 = 0;
    PlanResult result;
    std::vector<std::uint32_t> keep;
    // Adds to `stage` the time and the checks (count now: `checks_now`) since the last call.
    void Stage(PlanStage& stage, std::size_t checks_now);
  };
  // Checks the map's resolution, drops what another map version settled, and starts the counts.
  void BeginQuery(const CollisionChecker& checker, QueryRun* run);
  // The deformations of a query's start and goal, or why the query ends before any search.
  struct EndDeformations {
    std::uint32_t start = 0, goal = 0;
    std::optional<PlanStatus> stop;  // kInvalidStart, kInvalidGoal or kNoPath: the query ends.
    EndRefusal refusal = EndRefusal::kNone;
    std::string message;
  };
  EndDeformations ChooseEndDeformations(const PlanQuery& query, const CollisionChecker& checker);
  // The query end's node at deformation d and X, and nodes of the deformations joined to d there.
  std::uint32_t AddQueryEnd(std::uint32_t d, const Pose& X, const CollisionChecker& checker);
  // Both ends' nodes, joined by an edge when they can be; sets run->keep.
  void AddQueryEnds(const PlanQuery& query, const CollisionChecker& checker, std::uint32_t ds,
                    std::uint32_t dg, QueryRun* run);
  // When the search has no path: makes room and grows until start and goal may be joined.
  // @returns the bound that stops the query, or kNone to search again.
  BudgetLimit GrowUntilJoined(const PlanQuery& query, const CollisionChecker& checker,
                              QueryRun* run);
  enum class Proposal { kFree, kBlocked, kLate };
  // Lazy PRM: checks a proposed path's nodes, then its edges coarse to fine (kLate: the deadline
  // passed first).
  Proposal CheckProposedPath(const std::vector<std::uint32_t>& edge_path,
                             const CollisionChecker& checker, const WorkBudget& budget,
                             QueryRun* run);
  // The query's result with `status` and `message`, its statistics filled in.
  PlanResult FinishQuery(PlanStatus status, std::string message, const PlanQuery& query,
                         QueryRun* run);
  // kNoPath, stopped by `limit`: the nodes the query's ends added go again.
  PlanResult FailQuery(BudgetLimit limit, const PlanQuery& query, QueryRun* run);
  // The bound that stops the query's search (deadline, checks), or kNone.
  BudgetLimit SearchLimit(const WorkBudget& budget, std::size_t checks_at_start) const;
  // The bound that stops the query's growth (those of SearchLimit, its node and edge budgets, the
  // roadmap's cap), or kNone.
  BudgetLimit GrowthLimit(const WorkBudget& budget, std::size_t checks_at_start) const;
  bool OutOfWork(const WorkBudget& budget, std::size_t checks_at_start) const {
    return GrowthLimit(budget, checks_at_start) != BudgetLimit::kNone;
  }
  std::string BudgetMessage(BudgetLimit limit, const WorkBudget& budget,
                            std::size_t checks_at_start) const;
  // Whether the roadmap is over budget.max_nodes, or its memory over budget.max_memory_bytes.
  bool OverLimits(std::size_t max_nodes, std::size_t max_memory_bytes) const;
  // Makes room for this query's growth when the roadmap is at its cap: evicts what served least,
  // never the nodes in `keep` (renumbered in place). @returns false when nothing could go.
  bool MakeRoom(const WorkBudget& budget, std::vector<std::uint32_t>* keep);
  // Evicts up to `count` nodes, those that served least first: nodes no found path used before
  // those that one did (longest ago first); among equals blocked, then unchecked, then free
  // ones, farthest from the recent queries' ends first; never those in `keep` (renumbered in
  // place). @returns the nodes evicted.
  std::size_t EvictLeastServed(std::size_t count, std::vector<std::uint32_t>* keep);
  // Removes the nodes with remove[n] set, their edges with them, and renumbers the rest in
  // order; `keep` (node indices) is renumbered in place. The search must be Reset afterwards.
  void RemoveNodes(const std::vector<char>& remove, std::vector<std::uint32_t>* keep);
  void AddToPlacementIndex(std::uint32_t n, std::uint32_t deformation, const Pose& X_WO);
  void ClearPlacementIndex();
  static bool PastDeadline(const WorkBudget& budget);
  // The search's length weight for a query that is to return `returned`: 1 for the proven best.
  static double LengthWeight(ReturnedPath returned);
  // Starts the query's search between its start and goal nodes over the current states, its
  // length bound inflated by LengthWeight(returned).
  void ResetSearch(std::uint32_t start, std::uint32_t goal, ReturnedPath returned);
  // Whether a kBest query has passed the point where it falls back to the kFirst search.
  static bool PastFallbackPoint(const WorkBudget& budget, const QueryRun& run,
                                std::size_t checks_now);
  PlannedPath BuildPath(std::uint32_t start, const std::vector<std::uint32_t>& edge_path,
                        const CollisionChecker& checker, const WorkBudget& budget);
  Pose SamplePlacement();
  double EdgeLength(std::uint32_t a, std::uint32_t b, const std::vector<Pose>& via,
                    std::int64_t path) const;
  std::int64_t PathBetween(std::uint32_t da, std::uint32_t db) const;
  std::vector<std::uint32_t> AllowedDeformations() const;

  const DeformationLibrary& library_;
  PlacementBounds bounds_;
  RoadmapOptions options_;
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  DeformationSet deformations_;
  EquilibriumSolver solver_;
  EquilibriumSolver end_solver_;  // the query ends' warm solves, with fewer iterations.
  double radius_ = 0.0;           // m, the largest ShapeRadius of the library: scales rotations.
  double check_step_ = 0.0;       // m.
  // Nodes, edges, cells, states and the search's view of them; made once the options are valid.
  std::unique_ptr<RoadmapGraph> graph_;
  // §4.3 local planner: checks, swept cells, the deformation halves' cache and the check counts.
  std::unique_ptr<LocalPlanner> local_;
  // Components of the graph without known-blocked items, kept while the roadmap only grows (after
  // a search found no path): a growth round that leaves start and goal apart needs no search.
  std::vector<std::uint32_t> component_;
  bool components_valid_ = false;
  std::uint32_t FindComponent(std::uint32_t n);
  void BuildComponents();
  std::vector<std::unique_ptr<PlacementIndex>> placement_index_;  // per deformation.
  std::uint64_t map_version_ = 0;
  double resolution_ = 0.0;
  std::uint32_t queries_ = 0;  // Plan calls so far.
  // This query's growth: nodes and edges added (AddNode, AddEdge), nodes evicted.
  std::size_t query_nodes_added_ = 0, query_edges_added_ = 0, query_evicted_ = 0;
  // Node checks since construction, and how many of them found the placement not free.
  std::size_t node_checks_ = 0, node_checks_blocked_ = 0;
  // Where the recent queries' ends were (origins of X_WO, W), newest last: eviction keeps what
  // lies near them.
  std::vector<Eigen::Vector3d> recent_ends_;
  std::size_t query_edge_checks_ = 0;
  std::vector<std::uint32_t> partly_checked_;  // edges with verified > 0 in this query.
  std::uint32_t rigid_deformation_ = 0;        // the start deformation while options_.rigid.
  bool have_rigid_deformation_ = false;
};

}  // namespace deformd::planner
