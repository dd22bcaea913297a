// The roadmap's bounds (DESIGN.md §5): what it holds in memory, and eviction of what served least
// when a query's growth would take it past its cap, so that a failed request cannot leave the
// roadmap unable to answer a query it answered before.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "deformd/planner/roadmap/roadmap_planner.h"
#include "local_planner.h"

namespace deformd::planner {
namespace {

constexpr std::size_t kBlock = 16;  // estimated allocator overhead of one heap block.
// Per node, the placement index's point, node id and share of its trees.
constexpr std::size_t kPlacementIndexBytes = 96;
constexpr std::uint32_t kGone = RoadmapGraph::kGone;

template <class Map>
std::size_t HashMapBytes(const Map& map) {
  return map.bucket_count() * sizeof(void*) +
         map.size() * (sizeof(typename Map::value_type) + sizeof(void*) + kBlock);
}

}  // namespace

RoadmapMemory RoadmapPlanner::MemoryEstimate() const {
  RoadmapMemory m;
  m.nodes =
      graph_->nodes().capacity() * sizeof(Node) + graph_->nodes().size() * kPlacementIndexBytes;
  for (const Node& n : graph_->nodes()) {
    m.nodes += n.edges.capacity() * sizeof(std::uint32_t) + (n.edges.capacity() > 0 ? kBlock : 0);
  }
  m.edges = graph_->edges().capacity() * sizeof(Edge);
  for (const Edge& e : graph_->edges()) {
    m.edges += e.via.capacity() * sizeof(Pose) + (e.via.capacity() > 0 ? kBlock : 0);
  }
  m.cells = graph_->cells().MemoryBytes();
  m.witnesses = HashMapBytes(graph_->witnesses());
  m.search = graph_->SearchMemoryBytes() + component_.capacity() * sizeof(std::uint32_t);
  m.caches = deformations_.MemoryBytes() + local_->MemoryBytes() +
             partly_checked_.capacity() * sizeof(std::uint32_t);
  return m;
}

bool RoadmapPlanner::OverLimits(std::size_t max_nodes, std::size_t max_memory_bytes) const {
  if (graph_->nodes().size() > max_nodes) return true;
  return max_memory_bytes > 0 && MemoryEstimate().total() > max_memory_bytes;
}

void RoadmapPlanner::RemoveNodes(const std::vector<char>& remove,
                                 std::vector<std::uint32_t>* keep) {
  const RoadmapGraph::Renumbering to = graph_->RemoveNodes(remove);
  ClearPlacementIndex();
  component_.clear();
  components_valid_ = false;
  local_->ForgetHalfChecks();  // keyed by node; a cache of the current map's checks.
  for (std::uint32_t n = 0; n < graph_->num_nodes(); ++n) {
    AddToPlacementIndex(n, graph_->node(n).deformation, graph_->node(n).X_WO);
  }
  std::vector<std::uint32_t> partly;
  for (std::uint32_t e : partly_checked_) {
    if (e < to.edge_to.size() && to.edge_to[e] != kGone) partly.push_back(to.edge_to[e]);
  }
  partly_checked_.swap(partly);
  if (keep != nullptr) {
    for (std::uint32_t& n : *keep) n = n < to.node_to.size() ? to.node_to[n] : kGone;
  }
}

std::size_t RoadmapPlanner::EvictLeastServed(std::size_t count, std::vector<std::uint32_t>* keep) {
  std::vector<char> kept(graph_->nodes().size(), 0);
  if (keep != nullptr) {
    for (std::uint32_t n : *keep) {
      if (n < kept.size()) kept[n] = 1;
    }
  }
  // Least served first: never on a found path, then on one longest ago; among equals those
  // known blocked, then unchecked, then free, each the farthest from the recent queries' ends
  // first.
  auto rank = [](CheckState s) {
    return s == CheckState::kBlocked ? 0 : s == CheckState::kUnchecked ? 1 : 2;
  };
  std::vector<std::tuple<std::uint32_t, int, double, std::uint32_t>> order;
  order.reserve(graph_->nodes().size());
  for (std::uint32_t n = 0; n < graph_->nodes().size(); ++n) {
    if (kept[n]) continue;
    double nearest = 0.0;
    if (!recent_ends_.empty()) {
      nearest = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3d& p : recent_ends_) {
        nearest = std::min(nearest, (graph_->nodes()[n].X_WO.translation() - p).norm());
      }
    }
    order.emplace_back(graph_->nodes()[n].served, rank(graph_->nodes()[n].state), -nearest, n);
  }
  count = std::min(count, order.size());
  if (count == 0) return 0;
  std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(count - 1),
                   order.end());
  std::vector<char> remove(graph_->nodes().size(), 0);
  for (std::size_t i = 0; i < count; ++i) remove[std::get<3>(order[i])] = 1;
  RemoveNodes(remove, keep);
  return count;
}

bool RoadmapPlanner::MakeRoom(const WorkBudget& budget, std::vector<std::uint32_t>* keep) {
  // Room for the rest of this query's growth (at most half the cap), evicted at once: a
  // renumbering costs a pass over the roadmap.
  const std::size_t left =
      budget.max_new_nodes > query_nodes_added_ ? budget.max_new_nodes - query_nodes_added_ : 0;
  const std::size_t want = std::max<std::size_t>(1, std::min(left, budget.max_nodes / 2));
  std::size_t count = 0;
  if (graph_->nodes().size() + want > budget.max_nodes)
    count = graph_->nodes().size() + want - budget.max_nodes;
  bool over_memory = false;
  if (budget.max_memory_bytes > 0) {
    RoadmapMemory m = MemoryEstimate();
    if (m.total() > budget.max_memory_bytes && m.caches > budget.max_memory_bytes / 4) {
      // Walked deformation paths are walked again (deterministically) when an edge needs them.
      deformations_.DropWalkedStates();
      m = MemoryEstimate();
    }
    if (!graph_->nodes().empty()) {
      const double per_node =
          static_cast<double>(m.total() - m.caches) / static_cast<double>(graph_->nodes().size());
      const double room =
          static_cast<double>(budget.max_memory_bytes) - static_cast<double>(m.total());
      const double needed = static_cast<double>(want) * per_node - room;
      if (needed > 0.0) {
        count =
            std::max(count, static_cast<std::size_t>(std::ceil(needed / std::max(per_node, 1.0))));
      }
    }
    over_memory = m.total() > budget.max_memory_bytes;
  }
  if (count == 0) return true;
  const std::size_t evicted = EvictLeastServed(count, keep);
  query_evicted_ += evicted;
  return evicted > 0 || (!over_memory && graph_->nodes().size() < budget.max_nodes);
}

std::size_t RoadmapPlanner::EnforceLimits(std::size_t max_nodes, std::size_t max_memory_bytes) {
  std::size_t evicted = 0;
  if (graph_->nodes().size() > max_nodes)
    evicted += EvictLeastServed(graph_->nodes().size() - max_nodes, nullptr);
  if (max_memory_bytes == 0) return evicted;
  RoadmapMemory m = MemoryEstimate();
  if (m.total() > max_memory_bytes && m.caches > max_memory_bytes / 4) {
    deformations_.DropWalkedStates();
    m = MemoryEstimate();
  }
  // The bytes per node are an average: evict a tenth more than it says, and again if short.
  for (int pass = 0; pass < 8 && m.total() > max_memory_bytes && !graph_->nodes().empty(); ++pass) {
    const double per_node =
        static_cast<double>(m.total() - m.caches) / static_cast<double>(graph_->nodes().size());
    const double excess = static_cast<double>(m.total() - max_memory_bytes);
    const std::size_t count =
        static_cast<std::size_t>(std::ceil(1.1 * excess / std::max(per_node, 1.0)));
    const std::size_t n = EvictLeastServed(std::max<std::size_t>(count, 1), nullptr);
    if (n == 0) break;
    evicted += n;
    m = MemoryEstimate();
  }
  return evicted;
}

}  // namespace deformd::planner
