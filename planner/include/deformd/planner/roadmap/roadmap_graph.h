// The roadmap's graph (DESIGN.md §5): nodes (deformation, X_WO), edges, the workspace cells each
// checked item sweeps, and each item's check state, with Settle as the one writer of a state and
// of what goes with it (after OMPL's LazyPRM, which keeps validity in the graph and settles it in
// one place). It also keeps the search's view of the graph (adjacency, blocked items) in step.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "deformd/planner/geometry.h"
#include "deformd/planner/roadmap/cell_index.h"
#include "deformd/planner/roadmap/item_id.h"
#include "deformd/planner/roadmap/lifelong_search.h"

namespace deformd::planner {

class RoadmapGraph {
 public:
  enum class CheckState : std::uint8_t { kUnchecked, kFree, kBlocked };

  struct Node {
    std::uint32_t deformation = 0;  // index in RoadmapPlanner::deformations().
    Pose X_WO = Pose::Identity();
    CheckState state = CheckState::kUnchecked;
    // The query (1, 2, ...) whose growth added it unchecked and counted it against its work budget
    // as one check (as a checked placement was): its first check in that query is not counted
    // again. 0: none.
    std::uint32_t prepaid = 0;
    // The last query (1, 2, ...) whose found path went through it; 0: none. Eviction keeps these.
    std::uint32_t served = 0;
    std::vector<std::uint32_t> edges;
  };

  static constexpr std::uint32_t kNoHit = std::numeric_limits<std::uint32_t>::max();

  // The local path from node a to node b: the rigid motion at a's deformation from a's placement
  // through `via` to b's, then deformation path `path` (-1: same deformation) at b's placement.
  struct Edge {
    std::uint32_t a = 0, b = 0;
    std::vector<Pose> via;
    std::int64_t path = -1;
    double length = 0.0;  // d_d + d_r, m.
    CheckState state = CheckState::kUnchecked;
    bool broken = false;  // its deformation path cannot be walked: blocked whatever the map.
    // While unchecked: how many of its configurations, in coarse-to-fine order, this query found
    // free so far (a lazy check proceeds a level at a time over the whole proposed path).
    std::uint32_t verified = 0;
    // The configuration (index along the motion, rigid part first) that was last found in
    // collision, checked first when a map change re-opens the edge; none when >= the motion's size.
    std::uint32_t hit = kNoHit;
  };

  // What a check decided for an item, as Settle records it.
  struct Verdict {
    CheckState state = CheckState::kUnchecked;
    // kFree: the cells its configurations sweep; kBlocked by a collision: those a map change
    // must free to re-open it.
    std::vector<CellKey> cells;
    Box3 witness;  // kBlocked by a collision: the checker's witness (empty: none named).
    // kBlocked whatever the map (a configuration leaves the workspace, or an edge's deformation
    // path cannot be walked): no cells and no witness, so no map change re-opens it.
    bool broken = false;
    // An edge blocked by a collision: the configuration that collided, checked first when a
    // change re-opens the edge. kNoHit when free or broken.
    std::uint32_t hit = kNoHit;

    static Verdict Free(std::vector<CellKey> cells);
    static Verdict Collided(std::vector<CellKey> cells, const Box3& witness,
                            std::uint32_t hit = kNoHit);
    static Verdict Broken();
  };

  // How RemoveNodes renumbered the items: old index to new, kGone for a removed one.
  static constexpr std::uint32_t kGone = std::numeric_limits<std::uint32_t>::max();
  struct Renumbering {
    std::vector<std::uint32_t> node_to, edge_to;
  };

  // An empty graph whose cell index has cells of `cell_size` (m).
  // @throws std::invalid_argument when cell_size <= 0.
  explicit RoadmapGraph(double cell_size);

  std::size_t num_nodes() const { return nodes_.size(); }
  std::size_t num_edges() const { return edges_.size(); }
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<Edge>& edges() const { return edges_; }
  const Node& node(std::uint32_t n) const { return nodes_[n]; }
  const Edge& edge(std::uint32_t e) const { return edges_[e]; }
  CheckState state(ItemId item) const {
    return item.is_node() ? nodes_[item.index].state : edges_[item.index].state;
  }
  const CellIndex& cells() const { return *cells_; }
  // By ItemId::Dense: the witness box of the collision that blocked the item, for the items
  // blocked by a collision whose checker named one.
  const std::unordered_map<std::uint32_t, Box3>& witnesses() const { return witness_; }
  // The witness of `item` (empty: none known).
  Box3 witness(ItemId item) const;

  // A new unchecked node; `prepaid`: the query whose growth counted its first check (0: none).
  std::uint32_t AddNode(std::uint32_t deformation, const Pose& X_WO, std::uint32_t prepaid = 0);
  // A new unchecked edge between existing nodes a and b, of length `length` (m, >= 0).
  std::uint32_t AddEdge(std::uint32_t a, std::uint32_t b, std::vector<Pose> via, std::int64_t path,
                        double length);

  // The one writer of an item's check state and of what goes with it: its cells, its witness
  // (kept only while blocked by a collision), an edge's hit, broken flag and partial progress, a
  // node's prepaid check (spent once it has a verdict), and the search's block.
  void Settle(ItemId item, Verdict verdict);
  // The one definition of what a reset clears: the item becomes unchecked, without cells or
  // witness; an edge keeps its hit (checked first next time).
  void Reopen(ItemId item);
  // Re-opens every item but the broken edges (the workspace does not change).
  void ResetAll();
  // Records that an unchecked edge's first `verified` configurations, in coarse-to-fine order,
  // are free in this query (0: none known).
  void SetVerified(std::uint32_t e, std::uint32_t verified);
  // Records that query `query`'s found path went through node n.
  void MarkServed(std::uint32_t n, std::uint32_t query) { nodes_[n].served = query; }

  // Removes the nodes with remove[n] set and their edges, renumbers the rest in order (cells and
  // witnesses move with their items) and rebuilds the search's graph.
  Renumbering RemoveNodes(const std::vector<char>& remove);

  // Starts a search between nodes start and goal over the current states: Lifelong Planning A*
  // on (deformation changes, length) with `heuristic`, a consistent lower bound on both from a
  // node to the goal, its length part inflated by `length_weight` (LifelongSearch::Reset).
  // @pre start, goal < num_nodes(), length_weight >= 1.
  void StartSearch(std::uint32_t start, std::uint32_t goal,
                   std::function<SearchCost(std::uint32_t)> heuristic, double length_weight = 1.0);
  // The edges of a path from start to goal over items not blocked with the fewest changes and
  // at most length_weight times the shortest length with those, or nullopt.
  // @pre StartSearch was called.
  std::optional<std::vector<std::uint32_t>> ShortestPath() { return search_.ShortestPath(); }
  std::size_t SearchMemoryBytes() const { return search_.MemoryBytes(); }

 private:
  // Records for `item` the witness of the collision that blocked it (empty: none). Settle's.
  void SetWitness(ItemId item, const Box3& witness);

  std::vector<Node> nodes_;
  std::vector<Edge> edges_;
  std::unique_ptr<CellIndex> cells_;  // by ItemId::Dense; stable address for CellCollector.
  // By ItemId::Dense. Sparse: most items are free or unchecked, and a dense vector over every
  // edge would grow (and fault in) megabytes.
  std::unordered_map<std::uint32_t, Box3> witness_;
  // The search's view of the graph (adjacency with lengths and deformation changes, blocked
  // items), incremental over the Lazy PRM rounds of one query.
  LifelongSearch search_;
};

}  // namespace deformd::planner
