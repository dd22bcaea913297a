// Map intake: hostile maps of a few bytes are clipped to the workspace or refused before they
// cost anything, the clip keeps exactly what lies inside, and the decode's memory estimate holds
// against the heap a decode takes.
#include "deformd/perception/map_intake.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <fstream>
#include <sstream>
#include <string>

namespace deformd::perception {
namespace {

const std::string kGeb079 = DEFORMD_DATA_DIR "/octomap/geb079.bt";

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

planner::Box3 Box(double x0, double y0, double z0, double x1, double y1, double z1) {
  return planner::Box3(Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1));
}

MapAdmission Cell() {
  MapAdmission a;
  a.workspace = Box(-1.25, -1.25, -0.25, 1.25, 1.25, 1.75);
  return a;
}

// A binary tree whose root's children 0..7 are all occupied: the whole 655 m cube at 0.01 m.
const std::string kAllOccupied("\xAA\xAA", 2);

TEST(MapIntake, EightOccupiedChildrenOfTheRootAreClippedToTheWorkspace) {
  const MapAdmission a = Cell();
  const AdmittedMap m = AdmitMessage("OcTree", 0.01, true, kAllOccupied, a);
  ASSERT_TRUE(m.ok()) << m.error;
  const double volume = a.workspace.volume();  // 12.5 m^3
  EXPECT_GE(m.cost.occupied_volume, volume);
  // Leaves straddling the boundary are split to within a fortieth of the smallest side.
  EXPECT_LE(m.cost.occupied_volume, 1.2 * volume);
  EXPECT_LT(m.cost.nodes, 200000u);
  const MapStats stats = ComputeMapStats(*m.map);
  EXPECT_TRUE(stats.occupied_bounds.contains(a.workspace));
  EXPECT_TRUE(Box(-1.4, -1.4, -0.4, 1.4, 1.4, 1.9).contains(stats.occupied_bounds));
}

TEST(MapIntake, RefusesTheClippedMapOverTheVolumeLimitNamingBoth) {
  MapAdmission a = Cell();
  a.cost.max_occupied_volume = 5.0;
  const AdmittedMap m = AdmitMessage("OcTree", 0.01, true, kAllOccupied, a);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error.find("the map clipped to the workspace occupies 1"), std::string::npos)
      << m.error;
  EXPECT_NE(m.error.find("m^3, over the limit of 5 m^3"), std::string::npos) << m.error;
}

TEST(MapIntake, RefusesAClippedMapOverTheLeafLimitAsSoonAsItIsReached) {
  MapAdmission a = Cell();
  a.cost.max_occupied_leaves = 1000;
  const AdmittedMap m = AdmitMessage("OcTree", 0.01, true, kAllOccupied, a);
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error.find("more than the limit of 1000 occupied leaves"), std::string::npos)
      << m.error;
}

TEST(MapIntake, RefusesARootWithoutChildren) {
  const AdmittedMap m = AdmitMessage("OcTree", 0.01, true, std::string(2, '\0'), Cell());
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error.find("the tree is its root node alone"), std::string::npos) << m.error;
}

// Five records, each the first child of the previous: an occupied cube of 2^11 leaves (20.48 m
// at 0.01 m) at the far corner (-327 m) of the tree.
std::string FarBlock() {
  std::string s;
  for (int i = 0; i < 4; ++i) s += std::string("\x03\x00", 2);  // child 0 has children
  s += std::string("\x02\x00", 2);                              // child 0 occupied
  return s;
}

TEST(MapIntake, AnOccupiedBlockFarOutsideTheWorkspaceLeavesNothing) {
  ASSERT_EQ(FarBlock().size(), 10u);
  const AdmittedMap m = AdmitMessage("OcTree", 0.01, true, FarBlock(), Cell());
  ASSERT_TRUE(m.ok()) << m.error;
  EXPECT_EQ(m.cost.occupied_leaves, 0u);
  EXPECT_EQ(m.cost.occupied_volume, 0.0);
  EXPECT_EQ(m.map->num_nodes(), 0u);
  EXPECT_EQ(ComputeMapStats(*m.map).num_occupied_leaves, 0u);
}

// A complete tree of free leaves 8 levels deep, and `extra` of its deepest nodes split into 8 free
// leaves again: 19.2 million nodes + 8 per extra, in 2 bytes per node with children.
std::string FreeTree(std::size_t extra) {
  std::string s;
  std::size_t left = extra;
  // Depth 8 nodes are inner only while `extra` lasts: build levels 0..7 as inner, then at depth 8
  // records of free leaves for the first `extra` nodes and free leaves for the rest.
  struct Gen {
    std::string& s;
    std::size_t& left;
    void Node(int depth) {
      if (depth == 7) {  // its 8 children are depth-8 nodes: inner while `left` lasts
        unsigned codes = 0;
        int inner = 0;
        for (unsigned i = 0; i < 8; ++i) {
          const bool split = left > 0;
          if (split) {
            --left;
            ++inner;
          }
          codes |= (split ? 3u : 1u) << (2 * i);
        }
        s += static_cast<char>(codes & 0xFF);
        s += static_cast<char>(codes >> 8);
        for (int i = 0; i < inner; ++i) s += std::string("\x55\x55", 2);
        return;
      }
      s += std::string("\xFF\xFF", 2);
      for (int i = 0; i < 8; ++i) Node(depth + 1);
    }
  };
  Gen{s, left}.Node(0);
  return s;
}

TEST(MapIntake, FortyNineMillionFreeNodesAreRefusedBeforeAnythingIsAllocated) {
  const std::string data = FreeTree(3'790'000);
  EXPECT_NEAR(static_cast<double>(data.size()), 12.4e6, 0.1e6);
  const std::size_t heap = HeapBytesInUse();
  const AdmittedMap m = AdmitMessage("OcTree", 0.05, true, data, Cell());
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error.find("decoding the map would take about"), std::string::npos) << m.error;
  EXPECT_NE(m.error.find("(49493961 nodes), over the limit of 160 MB"), std::string::npos)
      << m.error;
  EXPECT_GT(m.cost.decode_bytes, std::size_t{1900} << 20);
  if (heap != 0) {
    EXPECT_LT(HeapBytesInUse(), heap + (std::size_t{1} << 20));
  }
}

TEST(MapIntake, ClipKeepsExactlyTheVoxelsInsideTheWorkspace) {
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  for (int k = -30; k < 30; ++k) {
    const double x = (k + 0.5) * 0.1;
    tree->updateNode(octomap::point3d(x, 0.05, 0.55), true);
    tree->updateNode(octomap::point3d(x, 0.05, 0.25), false);
  }
  const OccupancyMap map(tree, "OcTree");
  const planner::Box3 box = Box(-1.0, -1.0, 0.0, 1.0, 1.0, 1.0);
  const AdmittedMap m = ClipToWorkspace(map, box, 0.5, 0.0, {});
  ASSERT_TRUE(m.ok()) << m.error;
  EXPECT_EQ(m.cost.occupied_leaves, 20u);  // x in [-1, 1): 20 voxels of 0.1 m
  EXPECT_EQ(m.cost.free_leaves, 20u);
  const octomap::OcTree& clipped = m.map->octree();
  for (int k = -30; k < 30; ++k) {
    const double x = (k + 0.5) * 0.1;
    const octomap::OcTreeNode* n = clipped.search(x, 0.05, 0.55);
    const bool inside = x > -1.0 && x < 1.0;
    ASSERT_EQ(n != nullptr, inside) << x;
    if (inside) {
      EXPECT_TRUE(clipped.isNodeOccupied(n)) << x;
    }
  }
}

TEST(MapIntake, Geb079ClippedToARoomKeepsItsVoxelsThere) {
  const std::string bytes = ReadBytes(kGeb079);
  MapAdmission a;
  a.workspace = Box(-2.0, -2.0, -0.5, 2.0, 2.0, 2.0);
  const AdmittedMap m = AdmitFile(bytes, a);
  ASSERT_TRUE(m.ok()) << m.error;
  const DecodeResult whole = DecodeOctomapFile(bytes);
  ASSERT_TRUE(whole.ok());
  std::size_t inside = 0;
  const octomap::OcTree& tree = whole.map->octree();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3d centre(c.x(), c.y(), c.z()),
        half = Eigen::Vector3d::Constant(it.getSize() / 2);
    if (tree.isNodeOccupied(*it) &&
        a.workspace.contains(planner::Box3(centre - half, centre + half))) {
      ++inside;
      const octomap::OcTreeNode* n = m.map->octree().search(c);
      ASSERT_NE(n, nullptr) << c << " size " << it.getSize() << " depth " << it.getDepth();
      EXPECT_TRUE(m.map->octree().isNodeOccupied(n)) << c;
    }
  }
  EXPECT_GT(inside, 100u);
  EXPECT_GE(m.cost.occupied_leaves, inside);
  EXPECT_LT(m.cost.occupied_leaves, ComputeMapStats(*whole.map).num_occupied_leaves);
}

TEST(MapIntake, TheDecodeEstimateHoldsAgainstTheHeapItTakes) {
  const std::string bytes = ReadBytes(kGeb079);
  const std::size_t before = HeapBytesInUse();
  if (before == 0) GTEST_SKIP() << "the allocator does not say what it holds (sanitizers)";
  DecodeResult decoded = DecodeOctomapFile(bytes);
  ASSERT_TRUE(decoded.ok());
  const std::size_t measured = HeapBytesInUse() - before;
  std::cout << "geb079: " << decoded.map->num_nodes() << " nodes, estimated "
            << decoded.estimated_tree_bytes << " bytes, measured " << measured << " bytes\n";
  EXPECT_GT(static_cast<double>(measured), 0.8 * static_cast<double>(decoded.estimated_tree_bytes));
  EXPECT_LT(static_cast<double>(measured), 1.2 * static_cast<double>(decoded.estimated_tree_bytes));
}

TEST(MapIntake, AnEmptyMapSurvivesTheSavedEncoding) {
  const MapAdmission a = Cell();
  const AdmittedMap empty = AdmitMessage("OcTree", 0.01, true, FarBlock(), a);
  ASSERT_TRUE(empty.ok());
  const AdmittedMap back = AdmitSavedMap(EncodeSavedMap(*empty.map), a);
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(back.map->num_nodes(), 0u);
  EXPECT_DOUBLE_EQ(back.map->resolution(), 0.01);
  const AdmittedMap full = AdmitMessage("OcTree", 0.01, true, kAllOccupied, a);
  ASSERT_TRUE(full.ok());
  const AdmittedMap again = AdmitSavedMap(EncodeSavedMap(*full.map), a);
  ASSERT_TRUE(again.ok()) << again.error;
  EXPECT_EQ(again.cost.occupied_leaves, full.cost.occupied_leaves);
  EXPECT_FALSE(AdmitSavedMap("# deformd empty map, res -1\n", a).ok());
}

}  // namespace
}  // namespace deformd::perception
