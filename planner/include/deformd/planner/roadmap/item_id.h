// Names one item of a roadmap, a node or an edge, by its kind and its index among its kind, and
// gives it the one dense integer that the cell index and the witness map key items by.
#pragma once

#include <cstdint>

namespace deformd::planner {

struct ItemId {
  enum class Kind : std::uint8_t { kNode, kEdge };

  Kind kind = Kind::kNode;
  std::uint32_t index = 0;  // in RoadmapPlanner::nodes() or edges(), by kind.

  static constexpr ItemId Node(std::uint32_t n) { return {Kind::kNode, n}; }
  static constexpr ItemId Edge(std::uint32_t e) { return {Kind::kEdge, e}; }
  constexpr bool is_node() const { return kind == Kind::kNode; }
  constexpr bool is_edge() const { return kind == Kind::kEdge; }

  // Nodes and edges interleaved, 2n and 2e + 1: dense over a roadmap whose nodes and edges are
  // numbered densely, and what roadmap files store. @pre index < 2^31.
  constexpr std::uint32_t Dense() const { return 2 * index + (is_edge() ? 1u : 0u); }
  static constexpr ItemId FromDense(std::uint32_t dense) {
    return {dense % 2 == 0 ? Kind::kNode : Kind::kEdge, dense / 2};
  }

  friend constexpr bool operator==(ItemId x, ItemId y) {
    return x.kind == y.kind && x.index == y.index;
  }
  friend constexpr bool operator!=(ItemId x, ItemId y) { return !(x == y); }
};

}  // namespace deformd::planner
