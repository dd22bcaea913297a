#include "deformd/planner/roadmap/lifelong_search.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdlib>
#include <queue>
#include <random>
#include <vector>

namespace deformd::planner {
namespace {

// A random geometric graph in the unit square: lengths are Euclidean, the heuristic is the
// straight-line distance to the goal (consistent), and some edges change "deformation".
struct Graph {
  std::vector<Eigen::Vector2d> points;
  std::vector<int> deformation;  // with deformations on a line: by node, its place on it.
  struct E {
    std::uint32_t a, b;
    double length;
    int change;
  };
  std::vector<E> edges;
  std::vector<char> node_blocked, edge_blocked;
};

// Dijkstra on (changes, length) over unblocked items: the reference cost.
SearchCost Reference(const Graph& g, std::uint32_t start, std::uint32_t goal) {
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> adj(g.points.size());
  for (std::uint32_t e = 0; e < g.edges.size(); ++e) {
    adj[g.edges[e].a].emplace_back(g.edges[e].b, e);
    adj[g.edges[e].b].emplace_back(g.edges[e].a, e);
  }
  std::vector<SearchCost> best(g.points.size(), SearchCost::Infinite());
  using Entry = std::tuple<int, double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  best[start] = {0, 0.0};
  open.emplace(0, 0.0, start);
  while (!open.empty()) {
    const auto [c, l, n] = open.top();
    open.pop();
    if (SearchCost{c, l} != best[n]) continue;
    for (const auto& [m, e] : adj[n]) {
      if (g.edge_blocked[e] || g.node_blocked[m]) continue;
      const SearchCost next{c + g.edges[e].change, l + g.edges[e].length};
      if (next < best[m]) {
        best[m] = next;
        open.emplace(next.changes, next.length, m);
      }
    }
  }
  return best[goal];
}

// The cost of an edge path, checking that it is a connected, unblocked walk from start to goal.
SearchCost CostOf(const Graph& g, const std::vector<std::uint32_t>& path, std::uint32_t start,
                  std::uint32_t goal) {
  SearchCost cost{0, 0.0};
  std::uint32_t at = start;
  for (std::uint32_t e : path) {
    EXPECT_FALSE(g.edge_blocked[e]);
    EXPECT_TRUE(g.edges[e].a == at || g.edges[e].b == at) << "the path is not connected";
    at = g.edges[e].a == at ? g.edges[e].b : g.edges[e].a;
    EXPECT_FALSE(g.node_blocked[at]);
    cost.changes += g.edges[e].change;
    cost.length += g.edges[e].length;
  }
  EXPECT_EQ(at, goal);
  return cost;
}

// Lazy PRM rounds on random graphs, each answer checked against Dijkstra. With `twins`, that
// fraction of the nodes sits exactly on an earlier node, joined to it by a zero-length edge that
// changes nothing (a query end on a roadmap node): the search must stay correct there too, within
// `tolerance` (m) of the reference length. With `deformations` > 0, each node holds one of that
// many deformations on a line, edges join nodes at most one apart on it and change when they
// differ, and the heuristic's changes part is the distance along the line to the goal's. With
// `weight` w > 1 (the length part of the heuristic inflated), every round's path must have the
// reference's changes and at most w times its length: the bound ShortestPath states.
void RunLazyRounds(double twins, double tolerance, int deformations = 0, double weight = 1.0) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int longer = 0;  // rounds whose path was longer than the reference's (weight > 1).
  for (int trial = 0; trial < 20; ++trial) {
    Graph g;
    LifelongSearch search;
    auto add_node = [&] {
      if (!g.points.empty() && unit(rng) < twins) {
        const Eigen::Vector2d twin = g.points[rng() % g.points.size()];
        g.points.push_back(twin);
      } else {
        g.points.emplace_back(unit(rng), unit(rng));
      }
      g.deformation.push_back(deformations > 0 ? static_cast<int>(rng() % deformations) : 0);
      g.node_blocked.push_back(0);
      return search.AddNode();
    };
    auto add_edge = [&](std::uint32_t a, std::uint32_t b) {
      const auto e = static_cast<std::uint32_t>(g.edges.size());
      const double length = (g.points[a] - g.points[b]).norm() * (1.0 + 0.5 * unit(rng));
      const int change = deformations > 0 ? (g.deformation[a] != g.deformation[b] ? 1 : 0)
                                          : (unit(rng) < 0.2 ? 1 : 0);
      g.edges.push_back({a, b, length, change});
      g.edge_blocked.push_back(0);
      search.AddEdge(a, b, e, length, change);
    };
    auto connect = [&](std::uint32_t n) {
      for (std::uint32_t m = 0; m < n; ++m) {
        if ((g.points[n] - g.points[m]).norm() < 0.25 &&
            std::abs(g.deformation[n] - g.deformation[m]) <= 1)
          add_edge(n, m);
      }
    };
    for (int i = 0; i < 120; ++i) connect(add_node());
    const std::uint32_t start = 0, goal = 1;
    search.Reset(
        start, goal, [&](std::uint32_t n) { return g.node_blocked[n] != 0; },
        [&](std::uint32_t e) { return g.edge_blocked[e] != 0; },
        [&](std::uint32_t n) {
          return SearchCost{std::abs(g.deformation[n] - g.deformation[goal]),
                            (g.points[n] - g.points[goal]).norm()};
        },
        weight);
    for (int round = 0; round < 40; ++round) {
      const SearchCost want = Reference(g, start, goal);
      const auto path = search.ShortestPath();
      ASSERT_EQ(path.has_value(), !want.infinite()) << "trial " << trial << " round " << round;
      if (path) {
        const SearchCost got = CostOf(g, *path, start, goal);
        EXPECT_EQ(got.changes, want.changes) << "trial " << trial << " round " << round;
        if (weight == 1.0) {
          EXPECT_NEAR(got.length, want.length, tolerance);
        } else {
          EXPECT_LE(got.length, weight * want.length + tolerance)
              << "trial " << trial << " round " << round;
          longer += got.length > want.length + tolerance;
        }
      }
      // Lazy PRM's changes: block an edge and maybe a node of the found path, sometimes grow.
      if (path && !path->empty()) {
        const std::uint32_t e = (*path)[rng() % path->size()];
        g.edge_blocked[e] = 1;
        search.BlockEdge(e);
        const std::uint32_t n = g.edges[(*path)[rng() % path->size()]].b;
        if (n != start && n != goal && unit(rng) < 0.3) {
          g.node_blocked[n] = 1;
          search.BlockNode(n);
        }
      }
      if (!path || unit(rng) < 0.2) {
        for (int k = 0; k < 5; ++k) connect(add_node());
      }
    }
  }
  // The inflated search did take the freedom its bound gives (else the test would prove little).
  if (weight > 1.0) {
    EXPECT_GT(longer, 0);
  }
}

TEST(LifelongSearchTest, MatchesDijkstraWhileItemsAreBlockedAndAdded) { RunLazyRounds(0.0, 1e-9); }

TEST(LifelongSearchTest, MatchesDijkstraWithABoundOnTheChangesStillNeeded) {
  RunLazyRounds(0.0, 1e-9, 6);
}

TEST(LifelongSearchTest, ZeroLengthEdgesBetweenTwinNodesMakeNoParentCycle) {
  // Arcs count at least 1 nm, so a path of k twin edges may be k nm longer than the reference.
  RunLazyRounds(0.3, 1e-7);
}

TEST(LifelongSearchTest, AnInflatedLengthBoundKeepsTheFewestChangesAndBoundsTheLength) {
  for (double weight : {1.2, 2.0, 5.0}) {
    SCOPED_TRACE(weight);
    RunLazyRounds(0.0, 1e-9, 0, weight);
    RunLazyRounds(0.0, 1e-9, 6, weight);
    RunLazyRounds(0.3, 1e-7, 6, weight);
  }
}

TEST(LifelongSearchTest, ReportsNoPathAndAStartThatIsTheGoal) {
  LifelongSearch search;
  for (int i = 0; i < 3; ++i) search.AddNode();
  search.AddEdge(0, 1, 0, 1.0, 0);
  auto none = [](std::uint32_t) { return false; };
  auto zero = [](std::uint32_t) { return SearchCost{0, 0.0}; };
  search.Reset(0, 2, none, none, zero);
  EXPECT_FALSE(search.ShortestPath().has_value());
  search.AddEdge(1, 2, 1, 1.0, 1);
  const auto path = search.ShortestPath();
  ASSERT_TRUE(path.has_value());
  EXPECT_EQ(*path, (std::vector<std::uint32_t>{0, 1}));
  search.BlockNode(1);
  EXPECT_FALSE(search.ShortestPath().has_value());
  search.Reset(2, 2, none, none, zero);
  const auto here = search.ShortestPath();
  ASSERT_TRUE(here.has_value());
  EXPECT_TRUE(here->empty());
}

}  // namespace
}  // namespace deformd::planner
