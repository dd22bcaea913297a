#include "deformd/planner/roadmap/lifelong_search.h"

#include <algorithm>
#include <stdexcept>

#include "deformd/planner/check.h"

namespace deformd::planner {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
// The shortest arc, m. Two nodes joined by a zero-cost arc (same configuration, same
// deformation: a query end that coincides with a roadmap node, as on pipe-base) have equal costs,
// and re-deriving one may then take the other as its parent while the other hangs from it: a
// parent cycle of consistent nodes that LPA* never breaks. With every arc longer than this, no
// cycle costs nothing, so none can form; 1 nm changes no ranking that matters.
constexpr double kMinArcLength = 1e-9;

SearchCost Plus(const SearchCost& c, const LifelongSearch::Arc& arc) {
  return {c.changes + arc.change, c.length + arc.length};
}

}  // namespace

std::uint32_t LifelongSearch::AddNode() {
  const auto n = static_cast<std::uint32_t>(adjacent_.size());
  adjacent_.emplace_back();
  node_blocked_.push_back(0);
  g_.push_back(SearchCost::Infinite());
  rhs_.push_back(SearchCost::Infinite());
  parent_edge_.push_back(kNone);
  parent_node_.push_back(kNone);
  h_.emplace_back();
  h_known_.push_back(0);
  queued_key_.emplace_back();
  queued_.push_back(0);
  return n;
}

void LifelongSearch::AddEdge(std::uint32_t a, std::uint32_t b, std::uint32_t edge, double length,
                             int change) {
  if (edge >= edge_ends_.size()) {
    edge_ends_.resize(edge + 1, {kNone, kNone});
    edge_blocked_.resize(edge + 1, 0);
  }
  edge_ends_[edge] = {a, b};
  edge_blocked_[edge] = 0;
  length = std::max(length, kMinArcLength);
  adjacent_[a].push_back({b, edge, length, change});
  adjacent_[b].push_back({a, edge, length, change});
  if (active_) pending_new_edges_.push_back(edge);
}

void LifelongSearch::BlockNode(std::uint32_t n) {
  if (node_blocked_[n]) return;
  node_blocked_[n] = 1;
  if (active_) pending_nodes_.push_back(n);
}

void LifelongSearch::BlockEdge(std::uint32_t edge) {
  if (edge_blocked_[edge]) return;
  edge_blocked_[edge] = 1;
  if (active_) pending_edges_.push_back(edge);
}

void LifelongSearch::Reset(std::uint32_t start, std::uint32_t goal,
                           const std::function<bool(std::uint32_t)>& node_blocked,
                           const std::function<bool(std::uint32_t)>& edge_blocked,
                           std::function<SearchCost(std::uint32_t)> heuristic,
                           double length_weight) {
  DEFORMD_DEMAND(length_weight >= 1.0, "LifelongSearch: the length weight must be >= 1");
  for (std::uint32_t n = 0; n < adjacent_.size(); ++n) node_blocked_[n] = node_blocked(n) ? 1 : 0;
  for (std::uint32_t e = 0; e < edge_ends_.size(); ++e) {
    edge_blocked_[e] = edge_ends_[e].first != kNone && edge_blocked(e) ? 1 : 0;
  }
  std::fill(g_.begin(), g_.end(), SearchCost::Infinite());
  std::fill(rhs_.begin(), rhs_.end(), SearchCost::Infinite());
  std::fill(parent_edge_.begin(), parent_edge_.end(), kNone);
  std::fill(parent_node_.begin(), parent_node_.end(), kNone);
  std::fill(h_known_.begin(), h_known_.end(), 0);
  std::fill(queued_.begin(), queued_.end(), 0);
  open_ = {};
  heuristic_ = std::move(heuristic);
  length_weight_ = length_weight;
  start_ = start;
  goal_ = goal;
  active_ = true;
  expansions_ = 0;
  pending_nodes_.clear();
  pending_edges_.clear();
  pending_new_edges_.clear();
  rhs_[start] = SearchCost{0, 0.0};
  Push(start);
}

const SearchCost& LifelongSearch::H(std::uint32_t n) {
  if (!h_known_[n]) {
    const SearchCost h = heuristic_(n);
    h_[n] = {std::max(0, h.changes), std::max(0.0, h.length)};
    h_known_[n] = 1;
  }
  return h_[n];
}

LifelongSearch::Key LifelongSearch::KeyOf(std::uint32_t n) const {
  const SearchCost& m = std::min(g_[n], rhs_[n]);
  // h_ is filled by Push before any key of n is compared (H is called there).
  const SearchCost& h = h_[n];
  if (m.infinite() || h.infinite()) {
    return {std::numeric_limits<int>::max(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
  }
  // Weighted keys only for nodes whose cost dropped (or is new): an under-consistent node, whose
  // cost rose, keeps the consistent key, so it is re-derived before the goal can settle on it
  // (the keys of Anytime D*, Likhachev et al. 2005, which keep the bound with inflation).
  const double w = rhs_[n] < g_[n] ? length_weight_ : 1.0;
  return {m.changes + h.changes, m.length + w * h.length, m.length};
}

void LifelongSearch::Push(std::uint32_t n) {
  if (g_[n] == rhs_[n]) {
    queued_[n] = 0;  // consistent: not in the queue (a stale entry of it is skipped).
    return;
  }
  H(n);
  const Key k = KeyOf(n);
  queued_key_[n] = k;
  queued_[n] = 1;
  open_.emplace(std::get<0>(k), std::get<1>(k), std::get<2>(k), n);
}

// rhs(n) = min over unblocked neighbours m of g(m) + c(m, n), and the arc that achieves it.
void LifelongSearch::UpdateVertex(std::uint32_t n) {
  if (n != start_) {
    SearchCost best = SearchCost::Infinite();
    std::uint32_t via_edge = kNone, via_node = kNone;
    if (!node_blocked_[n]) {
      for (const Arc& arc : adjacent_[n]) {
        if (edge_blocked_[arc.edge] || node_blocked_[arc.node] || g_[arc.node].infinite()) continue;
        const SearchCost c = Plus(g_[arc.node], arc);
        if (c < best) {
          best = c;
          via_edge = arc.edge;
          via_node = arc.node;
        }
      }
    }
    rhs_[n] = best;
    parent_edge_[n] = via_edge;
    parent_node_[n] = via_node;
  }
  Push(n);
}

// g(from) just dropped: the arc from `from` may now be the best way into its other end.
void LifelongSearch::Relax(std::uint32_t from, const Arc& arc) {
  const std::uint32_t to = arc.node;
  if (to == start_ || edge_blocked_[arc.edge] || node_blocked_[to] || node_blocked_[from]) return;
  const SearchCost c = Plus(g_[from], arc);
  if (!(c < rhs_[to])) return;
  rhs_[to] = c;
  parent_edge_[to] = arc.edge;
  parent_node_[to] = from;
  Push(to);
}

void LifelongSearch::ApplyPending() {
  for (std::uint32_t n : pending_nodes_) {
    UpdateVertex(n);
    for (const Arc& arc : adjacent_[n]) {
      if (parent_node_[arc.node] == n && parent_edge_[arc.node] == arc.edge) UpdateVertex(arc.node);
    }
  }
  for (std::uint32_t e : pending_edges_) {
    for (std::uint32_t x : {edge_ends_[e].first, edge_ends_[e].second}) {
      if (parent_edge_[x] == e) UpdateVertex(x);
    }
  }
  for (std::uint32_t e : pending_new_edges_) {
    if (edge_blocked_[e]) continue;
    const auto [a, b] = edge_ends_[e];
    // The arcs were appended last to both ends' lists.
    for (auto [from, to] : {std::pair{a, b}, std::pair{b, a}}) {
      if (g_[from].infinite()) continue;
      for (auto it = adjacent_[from].rbegin(); it != adjacent_[from].rend(); ++it) {
        if (it->edge == e && it->node == to) {
          Relax(from, *it);
          break;
        }
      }
    }
  }
  pending_nodes_.clear();
  pending_edges_.clear();
  pending_new_edges_.clear();
}

// Drops stale entries; true when the queue's least key is below the goal's or the goal is not
// settled yet (the LPA* loop condition).
bool LifelongSearch::TopBelowGoal() {
  while (!open_.empty()) {
    const auto& [c, f, l, n] = open_.top();
    if (queued_[n] && queued_key_[n] == Key{c, f, l}) break;
    open_.pop();
  }
  if (open_.empty()) return false;
  const auto& [c, f, l, n] = open_.top();
  (void)n;
  if (rhs_[goal_] != g_[goal_]) return true;
  H(goal_);
  return Key{c, f, l} < KeyOf(goal_);
}

std::optional<std::vector<std::uint32_t>> LifelongSearch::ShortestPath() {
  DEFORMD_DEMAND(active_, "LifelongSearch::ShortestPath before Reset");
  ApplyPending();
  while (TopBelowGoal()) {
    const std::uint32_t n = std::get<3>(open_.top());
    open_.pop();
    queued_[n] = 0;
    ++expansions_;
    if (rhs_[n] < g_[n]) {  // over-consistent: settle it and offer it to its neighbours.
      g_[n] = rhs_[n];
      for (const Arc& arc : adjacent_[n]) Relax(n, arc);
    } else {  // under-consistent: its cost rose; re-derive it and whatever hung from it.
      g_[n] = SearchCost::Infinite();
      UpdateVertex(n);
      for (const Arc& arc : adjacent_[n]) {
        if (parent_node_[arc.node] == n && parent_edge_[arc.node] == arc.edge) {
          UpdateVertex(arc.node);
        }
      }
    }
  }
  if (g_[goal_].infinite() || g_[goal_] != rhs_[goal_]) return std::nullopt;
  std::vector<std::uint32_t> path;
  for (std::uint32_t n = goal_; n != start_;) {
    DEFORMD_DEMAND(path.size() <= adjacent_.size() && parent_edge_[n] != kNone,
                   "LifelongSearch: the parent chain does not reach the start");
    path.push_back(parent_edge_[n]);
    n = parent_node_[n];
  }
  std::reverse(path.begin(), path.end());
  return path;
}

std::size_t LifelongSearch::MemoryBytes() const {
  constexpr std::size_t kBlock = 16;
  std::size_t bytes = adjacent_.capacity() * sizeof(std::vector<Arc>);
  for (const auto& arcs : adjacent_) {
    bytes += arcs.capacity() * sizeof(Arc) + (arcs.capacity() > 0 ? kBlock : 0);
  }
  bytes += edge_ends_.capacity() * sizeof(edge_ends_[0]);
  bytes += node_blocked_.capacity() + edge_blocked_.capacity() + queued_.capacity();
  bytes += (g_.capacity() + rhs_.capacity()) * sizeof(SearchCost);
  bytes += (parent_edge_.capacity() + parent_node_.capacity()) * sizeof(std::uint32_t);
  bytes += h_.capacity() * sizeof(SearchCost) + h_known_.capacity();
  bytes += queued_key_.capacity() * sizeof(Key);
  bytes += open_.size() * sizeof(Entry);
  bytes += (pending_nodes_.capacity() + pending_edges_.capacity() + pending_new_edges_.capacity()) *
           sizeof(std::uint32_t);
  return bytes;
}

}  // namespace deformd::planner
