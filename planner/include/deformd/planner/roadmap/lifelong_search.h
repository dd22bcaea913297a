// The roadmap's shortest-path search, made incremental for Lazy PRM: Lifelong Planning A*
// (Koenig, Likhachev & Furcy, "Lifelong Planning A*", AIJ 2004). A lazy round blocks a few nodes
// or edges of the proposed path and a growth round adds some; LPA* repairs only the part of the
// search those changes affect instead of searching the whole roadmap again (§4.3 search).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <queue>
#include <tuple>
#include <utility>
#include <vector>

namespace deformd::planner {

// Path cost ordered lexicographically: fewest distinct-deformation changes first, then length (m).
struct SearchCost {
  int changes = 0;
  double length = 0.0;
  bool operator<(const SearchCost& o) const {
    return changes != o.changes ? changes < o.changes : length < o.length;
  }
  bool operator==(const SearchCost& o) const { return changes == o.changes && length == o.length; }
  bool operator!=(const SearchCost& o) const { return !(*this == o); }
  bool infinite() const { return changes == std::numeric_limits<int>::max(); }
  static SearchCost Infinite() { return {std::numeric_limits<int>::max(), 0.0}; }
};

// An undirected graph whose nodes and edges can be blocked (never unblocked while one search
// lasts) or added, and the shortest path between one start and one goal kept up to date.
class LifelongSearch {
 public:
  struct Arc {
    std::uint32_t node = 0, edge = 0;
    double length = 0.0;  // m, >= 0.
    int change = 0;       // 1 when the edge changes deformation.
  };

  // Graph changes; cheap, applied to the search at the next ShortestPath.
  std::uint32_t AddNode();  // @returns its index (0, 1, ...).
  // @pre a, b < num_nodes(), length >= 0; edge ids are the caller's, unique.
  void AddEdge(std::uint32_t a, std::uint32_t b, std::uint32_t edge, double length, int change);
  void BlockNode(std::uint32_t n);
  void BlockEdge(std::uint32_t edge);
  bool node_blocked(std::uint32_t n) const { return node_blocked_[n] != 0; }
  std::size_t num_nodes() const { return adjacent_.size(); }
  const std::vector<Arc>& arcs(std::uint32_t n) const { return adjacent_[n]; }

  // Starts a new search between start and goal (everything the previous one learned is dropped).
  // `node_blocked` and `edge_blocked` (by edge id) give the current blocked items; `heuristic`
  // must be a consistent lower bound on the cost from a node to the goal, in each part: the
  // changes of deformation still needed, and the length (infinite changes: the goal cannot be
  // reached from there). `length_weight` w >= 1 inflates the length part of the heuristic
  // (weighted A*): the search expands fewer nodes and ShortestPath's bound loosens to w.
  // @pre start, goal < num_nodes(), length_weight >= 1.
  void Reset(std::uint32_t start, std::uint32_t goal,
             const std::function<bool(std::uint32_t)>& node_blocked,
             const std::function<bool(std::uint32_t)>& edge_blocked,
             std::function<SearchCost(std::uint32_t)> heuristic, double length_weight = 1.0);

  // The edges of a path from start to goal over unblocked items, in order from the start, or
  // nullopt when there is none. It has the fewest changes of any such path, and a length at most
  // length_weight times the shortest with that many changes (w = 1: a cheapest path).
  // @pre Reset was called.
  std::optional<std::vector<std::uint32_t>> ShortestPath();
  double length_weight() const { return length_weight_; }

  // Bytes the graph and the search state hold (allocator overhead estimated).
  std::size_t MemoryBytes() const;

  // How many nodes the searches since Reset expanded (a measure of their work).
  std::size_t expansions() const { return expansions_; }

 private:
  // changes + heuristic, length + heuristic, length.
  using Key = std::tuple<int, double, double>;
  Key KeyOf(std::uint32_t n) const;
  const SearchCost& H(std::uint32_t n);
  void UpdateVertex(std::uint32_t n);
  void Relax(std::uint32_t from, const Arc& arc);
  void Push(std::uint32_t n);
  void ApplyPending();
  bool TopBelowGoal();

  std::vector<std::vector<Arc>> adjacent_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edge_ends_;  // by edge id.
  std::vector<char> node_blocked_, edge_blocked_;
  // Search state, per node.
  std::vector<SearchCost> g_, rhs_;
  std::vector<std::uint32_t> parent_edge_, parent_node_;
  std::vector<SearchCost> h_;
  std::vector<char> h_known_;
  std::vector<Key> queued_key_;
  std::vector<char> queued_;
  using Entry = std::tuple<int, double, double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open_;
  std::function<SearchCost(std::uint32_t)> heuristic_;
  double length_weight_ = 1.0;
  std::uint32_t start_ = 0, goal_ = 0;
  bool active_ = false;
  std::size_t expansions_ = 0;
  // Changes since the last ShortestPath.
  std::vector<std::uint32_t> pending_nodes_, pending_edges_, pending_new_edges_;
};

}  // namespace deformd::planner
