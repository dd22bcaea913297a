// The roadmap's graph: its items, their cells and witnesses, and the one writer of their states.
#include "deformd/planner/roadmap/roadmap_graph.h"

#include <algorithm>
#include <utility>

namespace deformd::planner {

RoadmapGraph::Verdict RoadmapGraph::Verdict::Free(std::vector<CellKey> cells) {
  Verdict v;
  v.state = CheckState::kFree;
  v.cells = std::move(cells);
  return v;
}

RoadmapGraph::Verdict RoadmapGraph::Verdict::Collided(std::vector<CellKey> cells,
                                                      const Box3& witness, std::uint32_t hit) {
  Verdict v;
  v.state = CheckState::kBlocked;
  v.cells = std::move(cells);
  v.witness = witness;
  v.hit = hit;
  return v;
}

RoadmapGraph::Verdict RoadmapGraph::Verdict::Broken() {
  Verdict v;
  v.state = CheckState::kBlocked;
  v.broken = true;
  return v;
}

RoadmapGraph::RoadmapGraph(double cell_size) : cells_(std::make_unique<CellIndex>(cell_size)) {}

Box3 RoadmapGraph::witness(ItemId item) const {
  const auto known = witness_.find(item.Dense());
  return known != witness_.end() ? known->second : Box3();
}

std::uint32_t RoadmapGraph::AddNode(std::uint32_t deformation, const Pose& X_WO,
                                    std::uint32_t prepaid) {
  const auto n = static_cast<std::uint32_t>(nodes_.size());
  Node node;
  node.deformation = deformation;
  node.X_WO = X_WO;
  node.prepaid = prepaid;
  nodes_.push_back(std::move(node));
  search_.AddNode();
  cells_->Clear(ItemId::Node(n).Dense());
  return n;
}

std::uint32_t RoadmapGraph::AddEdge(std::uint32_t a, std::uint32_t b, std::vector<Pose> via,
                                    std::int64_t path, double length) {
  const auto e = static_cast<std::uint32_t>(edges_.size());
  Edge edge;
  edge.a = a;
  edge.b = b;
  edge.length = length;
  edge.via = std::move(via);
  edge.path = path;
  edges_.push_back(std::move(edge));
  nodes_[a].edges.push_back(e);
  nodes_[b].edges.push_back(e);
  search_.AddEdge(a, b, e, length, nodes_[a].deformation != nodes_[b].deformation ? 1 : 0);
  cells_->Clear(ItemId::Edge(e).Dense());
  return e;
}

void RoadmapGraph::Settle(ItemId item, Verdict verdict) {
  const bool blocked = verdict.state == CheckState::kBlocked;
  if (verdict.broken) verdict.cells.clear();
  if (!blocked || verdict.broken) verdict.witness = Box3();
  if (item.is_node()) {
    Node& node = nodes_[item.index];
    node.state = verdict.state;
    node.prepaid = 0;
    if (blocked) search_.BlockNode(item.index);
  } else {
    Edge& edge = edges_[item.index];
    edge.state = verdict.state;
    edge.broken = blocked && verdict.broken;
    edge.verified = 0;
    edge.hit = verdict.hit;
    if (blocked) search_.BlockEdge(item.index);
  }
  cells_->Set(item.Dense(), std::move(verdict.cells));
  SetWitness(item, verdict.witness);
}

void RoadmapGraph::Reopen(ItemId item) {
  if (item.is_node()) {
    nodes_[item.index].state = CheckState::kUnchecked;
  } else {
    edges_[item.index].state = CheckState::kUnchecked;
  }
  cells_->Clear(item.Dense());
  SetWitness(item, Box3());
}

void RoadmapGraph::ResetAll() {
  for (std::uint32_t n = 0; n < nodes_.size(); ++n) Reopen(ItemId::Node(n));
  for (std::uint32_t e = 0; e < edges_.size(); ++e) {
    if (!edges_[e].broken) Reopen(ItemId::Edge(e));  // the workspace does not change.
  }
}

void RoadmapGraph::SetVerified(std::uint32_t e, std::uint32_t verified) {
  edges_[e].verified = verified;
}

void RoadmapGraph::SetWitness(ItemId item, const Box3& witness) {
  if (witness.isEmpty()) {
    witness_.erase(item.Dense());
    return;
  }
  witness_[item.Dense()] = witness;
}

RoadmapGraph::Renumbering RoadmapGraph::RemoveNodes(const std::vector<char>& remove) {
  Renumbering to;
  to.node_to.assign(nodes_.size(), kGone);
  std::vector<Node> old_nodes;
  std::vector<Edge> old_edges;
  old_nodes.swap(nodes_);
  old_edges.swap(edges_);
  to.edge_to.assign(old_edges.size(), kGone);
  search_ = LifelongSearch();
  const auto removed = static_cast<std::size_t>(std::count(remove.begin(), remove.end(), 1));
  nodes_.reserve(old_nodes.size() - std::min(removed, old_nodes.size()));
  edges_.reserve(old_edges.size());
  // The same order as AddNode and AddEdge, without their cell updates: the cells move with their
  // items below.
  for (std::uint32_t n = 0; n < old_nodes.size(); ++n) {
    if (n < remove.size() && remove[n]) continue;
    to.node_to[n] = static_cast<std::uint32_t>(nodes_.size());
    Node node = std::move(old_nodes[n]);
    node.edges.clear();
    search_.AddNode();
    if (node.state == CheckState::kBlocked) search_.BlockNode(to.node_to[n]);
    nodes_.push_back(std::move(node));
  }
  for (std::uint32_t e = 0; e < old_edges.size(); ++e) {
    Edge& edge = old_edges[e];
    const std::uint32_t a = to.node_to[edge.a], b = to.node_to[edge.b];
    if (a == kGone || b == kGone) continue;
    to.edge_to[e] = static_cast<std::uint32_t>(edges_.size());
    edge.a = a;
    edge.b = b;
    nodes_[a].edges.push_back(to.edge_to[e]);
    nodes_[b].edges.push_back(to.edge_to[e]);
    search_.AddEdge(a, b, to.edge_to[e], edge.length,
                    nodes_[a].deformation != nodes_[b].deformation ? 1 : 0);
    edges_.push_back(std::move(edge));
  }
  edges_.shrink_to_fit();
  // By ItemId::Dense, old to new.
  std::vector<std::uint32_t> item_to(2 * std::max(old_nodes.size(), old_edges.size()), kGone);
  for (std::uint32_t n = 0; n < old_nodes.size(); ++n) {
    if (to.node_to[n] != kGone) {
      item_to[ItemId::Node(n).Dense()] = ItemId::Node(to.node_to[n]).Dense();
    }
  }
  for (std::uint32_t e = 0; e < old_edges.size(); ++e) {
    if (to.edge_to[e] != kGone) {
      item_to[ItemId::Edge(e).Dense()] = ItemId::Edge(to.edge_to[e]).Dense();
    }
  }
  cells_->Renumber(item_to);
  std::unordered_map<std::uint32_t, Box3> witness;
  for (const auto& [item, box] : witness_) {
    if (item < item_to.size() && item_to[item] != kGone) witness.emplace(item_to[item], box);
  }
  witness_.swap(witness);
  return to;
}

void RoadmapGraph::StartSearch(std::uint32_t start, std::uint32_t goal,
                               std::function<SearchCost(std::uint32_t)> heuristic,
                               double length_weight) {
  search_.Reset(
      start, goal, [&](std::uint32_t n) { return nodes_[n].state == CheckState::kBlocked; },
      [&](std::uint32_t e) { return edges_[e].state == CheckState::kBlocked; },
      std::move(heuristic), length_weight);
}

}  // namespace deformd::planner
