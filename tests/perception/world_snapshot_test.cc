#include "deformd/perception/world_snapshot.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <set>

#include "deformd/perception/octomap_decoder.h"

namespace deformd::perception {
namespace {

const std::string kGeb079 = DEFORMD_DATA_DIR "/octomap/geb079.bt";

const OccupancyMap& Geb079() {
  static const OccupancyMap map = [] {
    DecodeResult r = ReadOctomapFile(kGeb079);
    if (!r.ok()) throw std::runtime_error(r.error);
    return *r.map;
  }();
  return map;
}

// Leaf voxels covered by `boxes` (each box an aligned cube of whole voxels).
double VoxelCount(const std::vector<planner::Box3>& boxes, double res) {
  double n = 0;
  for (const planner::Box3& b : boxes) n += b.volume() / (res * res * res);
  return n;
}

bool Covered(const std::vector<planner::Box3>& boxes, const Eigen::Vector3d& p) {
  for (const planner::Box3& b : boxes) {
    if (b.contains(p)) return true;
  }
  return false;
}

TEST(WorldSnapshot, FirstSnapshotChangesEveryOccupiedVoxel) {
  const auto s = WorldSnapshot::Build(Geb079(), {}, {}, nullptr);
  EXPECT_EQ(s->version(), 1u);
  EXPECT_EQ(s->changed_region().from_version, 0u);
  EXPECT_EQ(s->changed_region().to_version, 1u);
  const MapStats stats = ComputeMapStats(Geb079());
  const double res = Geb079().resolution();
  EXPECT_NEAR(VoxelCount(s->changed_region().boxes, res) * res * res * res, stats.occupied_volume,
              1e-6 * stats.occupied_volume);
  EXPECT_NEAR(static_cast<double>(s->num_occupied_voxels()) * res * res * res,
              stats.occupied_volume, 1e-6 * stats.occupied_volume);
  // OctoMap's coordinates are float; the snapshot's bounds come from exact keys.
  EXPECT_LT((s->map_occupied_bounds().min() - stats.occupied_bounds.min()).norm(), 1e-5);
  EXPECT_LT((s->map_occupied_bounds().max() - stats.occupied_bounds.max()).norm(), 1e-5);
}

TEST(WorldSnapshot, UnchangedMapYieldsNoChangeEvenWhenPrunedDifferently) {
  const auto a = WorldSnapshot::Build(Geb079(), {}, {}, nullptr);
  const auto b = WorldSnapshot::Build(Geb079(), {}, {}, a.get());
  EXPECT_EQ(b->version(), 2u);
  EXPECT_TRUE(b->changed_region().boxes.empty());
  // The same occupancy, every pruned leaf expanded to leaf depth.
  auto expanded = std::make_shared<octomap::OcTree>(Geb079().octree());
  expanded->expand();
  ASSERT_GT(expanded->size(), Geb079().octree().size());
  const auto c = WorldSnapshot::Build(OccupancyMap(expanded, "OcTree"), {}, {}, b.get());
  EXPECT_TRUE(c->changed_region().boxes.empty());
  EXPECT_EQ(c->num_occupied_voxels(), a->num_occupied_voxels());
}

// K voxels set occupied or free in a copy of the map: the change is exactly those K voxels.
TEST(WorldSnapshot, ChangedRegionIsExactlyTheFlippedVoxels) {
  const octomap::OcTree& original = Geb079().octree();
  auto copy = std::make_shared<octomap::OcTree>(original);
  std::vector<octomap::OcTreeKey> occupied_keys, other_keys;
  for (auto it = original.begin_leafs(16); it != original.end_leafs(); ++it) {
    if (it.getDepth() != 16) continue;  // pick leaf-depth voxels; pruned blocks below
    (original.isNodeOccupied(*it) ? occupied_keys : other_keys).push_back(it.getKey());
  }
  // A voxel inside a pruned block, so the copy must split it.
  std::vector<octomap::OcTreeKey> pruned_keys;
  for (auto it = original.begin_leafs(); it != original.end_leafs(); ++it) {
    if (it.getDepth() < 16 && original.isNodeOccupied(*it)) pruned_keys.push_back(it.getKey());
  }
  std::mt19937 rng(4);
  std::set<octomap::OcTreeKey, bool (*)(const octomap::OcTreeKey&, const octomap::OcTreeKey&)>
      flipped([](const octomap::OcTreeKey& a, const octomap::OcTreeKey& b) {
        return std::tie(a[0], a[1], a[2]) < std::tie(b[0], b[1], b[2]);
      });
  constexpr int kK = 40;
  while (flipped.size() < kK / 2) {
    flipped.insert(occupied_keys[rng() % occupied_keys.size()]);
  }
  for (const octomap::OcTreeKey& k : flipped) copy->setNodeValue(k, copy->getClampingThresMinLog());
  if (!pruned_keys.empty()) {
    const octomap::OcTreeKey k = pruned_keys[rng() % pruned_keys.size()];
    copy->setNodeValue(k, copy->getClampingThresMinLog());
    flipped.insert(k);
  }
  const std::size_t num_freed = flipped.size();
  std::vector<octomap::OcTreeKey> filled_keys;
  while (flipped.size() < kK) {
    // Free or unknown voxels next to the map (unknown ones are not in the tree at all).
    octomap::OcTreeKey k = other_keys[rng() % other_keys.size()];
    if (rng() % 2) k[2] = static_cast<octomap::key_type>(k[2] + 1);
    const octomap::OcTreeNode* n = original.search(k);
    if (n && original.isNodeOccupied(n)) continue;
    if (flipped.insert(k).second) {
      copy->setNodeValue(k, copy->getClampingThresMaxLog());
      filled_keys.push_back(k);
    }
  }
  const auto before = WorldSnapshot::Build(Geb079(), {}, {}, nullptr);
  const auto after = WorldSnapshot::Build(OccupancyMap(copy, "OcTree"), {}, {}, before.get());
  const std::vector<planner::Box3>& boxes = after->changed_region().boxes;
  const double res = Geb079().resolution();
  EXPECT_NEAR(VoxelCount(boxes, res), kK, 1e-6);
  for (const octomap::OcTreeKey& k : flipped) {
    const octomap::point3d c = original.keyToCoord(k);
    EXPECT_TRUE(Covered(boxes, Eigen::Vector3d(c.x(), c.y(), c.z())));
  }
  EXPECT_EQ(after->changed_region().from_version, before->version());
  // Which way each voxel went: the filled ones in `filled` only, the rest in `freed` only.
  const planner::ChangedRegion& region = after->changed_region();
  EXPECT_TRUE(region.sided);
  EXPECT_NEAR(VoxelCount(region.filled, res), static_cast<double>(filled_keys.size()), 1e-6);
  EXPECT_NEAR(VoxelCount(region.freed, res), static_cast<double>(num_freed), 1e-6);
  for (const octomap::OcTreeKey& k : flipped) {
    const octomap::point3d c = original.keyToCoord(k);
    const Eigen::Vector3d p(c.x(), c.y(), c.z());
    const bool filled = std::find(filled_keys.begin(), filled_keys.end(), k) != filled_keys.end();
    EXPECT_EQ(Covered(region.filled, p), filled);
    EXPECT_EQ(Covered(region.freed, p), !filled);
  }
  // And back again: the same K voxels, the other way round.
  const auto back = WorldSnapshot::Build(Geb079(), {}, {}, after.get());
  EXPECT_NEAR(VoxelCount(back->changed_region().boxes, res), kK, 1e-6);
  EXPECT_NEAR(VoxelCount(back->changed_region().freed, res),
              static_cast<double>(filled_keys.size()), 1e-6);
  EXPECT_NEAR(VoxelCount(back->changed_region().filled, res), static_cast<double>(num_freed), 1e-6);
}

TEST(WorldSnapshot, DifferenceOfIntervals) {
  const VoxelIntervals a = {{0, 8}, {16, 24}, {100, 164}};
  const VoxelIntervals b = {{0, 4}, {16, 24}, {120, 130}, {200, 201}};
  const VoxelIntervals a_not_b = {{4, 8}, {100, 120}, {130, 164}};
  const VoxelIntervals b_not_a = {{200, 201}};
  EXPECT_EQ(Difference(a, b), a_not_b);
  EXPECT_EQ(Difference(b, a), b_not_a);
  EXPECT_TRUE(Difference(a, a).empty());
  EXPECT_EQ(Difference(a, {}), a);
  EXPECT_TRUE(Difference({}, a).empty());
}

TEST(WorldSnapshot, SymmetricDifferenceOfIntervals) {
  const VoxelIntervals a = {{0, 8}, {16, 24}, {100, 164}};
  const VoxelIntervals b = {{0, 4}, {16, 24}, {120, 130}, {200, 201}};
  const VoxelIntervals expected = {{4, 8}, {100, 120}, {130, 164}, {200, 201}};
  EXPECT_EQ(SymmetricDifference(a, b), expected);
  EXPECT_TRUE(SymmetricDifference(a, a).empty());
  EXPECT_EQ(SymmetricDifference(a, {}), a);
  // [0, 8) is one cube of 2 voxels a side; [8, 9) one voxel at key (32768 + 2, ...) - origin.
  const std::vector<planner::Box3> boxes = IntervalsToBoxes({{0, 9}}, 0.5);
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_TRUE(boxes[0].min().isApprox(Eigen::Vector3d::Constant(-32768 * 0.5)));
  EXPECT_DOUBLE_EQ(boxes[0].sizes().x(), 1.0);
  EXPECT_DOUBLE_EQ(boxes[1].sizes().x(), 0.5);
  EXPECT_DOUBLE_EQ(boxes[1].min().x(), -32768 * 0.5 + 1.0);
}

TEST(WorldSnapshot, ClearanceMarginDilatesOccupiedVoxels) {
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  tree->updateNode(octomap::point3d(0.05f, 0.05f, 0.05f), true);
  const OccupancyMap one(tree, "OcTree");
  SnapshotOptions options;
  options.clearance_margin = 0.15;  // 1.5 voxels
  const auto s = WorldSnapshot::Build(one, {}, options, nullptr);
  EXPECT_DOUBLE_EQ(s->clearance_margin(), 0.15);
  // Voxels whose gap to the centre voxel is within 1.5 voxels: offsets in {-2..2}^3 with
  // gap (|d|-1)+ per axis: 27 (gap 0) + 6 face neighbours at 2 (gap 1) + 12 at (2,1,0)-type?
  // (gaps (1,0,0) -> 1 <= 2.25 yes; (1,1,0) -> 2 <= 2.25 yes; (1,1,1) -> 3 no).
  // |d| <= 1 on all axes: 27; one axis at 2, others <= 1: 6 * 9 = 54; two axes at 2: 12 * 3 = 36.
  EXPECT_EQ(s->num_occupied_voxels(), 27u + 54u + 36u);
  EXPECT_TRUE(s->map_occupied_bounds().isApprox(
      planner::Box3(Eigen::Vector3d::Constant(-0.2), Eigen::Vector3d::Constant(0.3)), 1e-9));
  // The decoded map stays as it was.
  EXPECT_EQ(ComputeMapStats(*s->map()).num_occupied_leaves, 1u);
}

// A valid full-format map whose root is one occupied leaf (the whole 65536^3 voxel cube): without
// a margin it is one block; with one, the dilation is refused instead of running for ever.
TEST(WorldSnapshot, RefusesADilationTooLargeToCompute) {
  std::string root_only(5, '\0');
  const float log_odds = 2.0f;
  std::memcpy(&root_only[0], &log_odds, sizeof log_odds);
  WorldState plain;
  ASSERT_TRUE(plain.UpdateFromMessage("OcTree", 0.1, false, root_only).accepted);
  EXPECT_EQ(plain.current()->num_occupied_voxels(), std::uint64_t{1} << 48);
  EXPECT_EQ(plain.current()->changed_region().boxes.size(), 1u);
  WorldState with_margin(SnapshotOptions{0.5, 0.1});
  const WorldState::UpdateResult r = with_margin.UpdateFromMessage("OcTree", 0.1, false, root_only);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.error.find("dilating the map by the clearance margin would visit"), std::string::npos)
      << r.error;
  EXPECT_EQ(with_margin.current()->version(), 0u);
}

TEST(WorldSnapshot, ObstacleChangesAreChangedRegions) {
  BoxObstacle box;
  box.size = Eigen::Vector3d(1, 2, 3);
  box.X_WB.translation() = Eigen::Vector3d(5, 0, 0);
  Scene scene;
  scene.boxes.push_back(box);
  const auto a = WorldSnapshot::Build(std::nullopt, scene, {}, nullptr);
  ASSERT_EQ(a->changed_region().boxes.size(), 1u);
  EXPECT_TRUE(a->changed_region().boxes[0].isApprox(
      planner::Box3(Eigen::Vector3d(4.5, -1, -1.5), Eigen::Vector3d(5.5, 1, 1.5))));
  EXPECT_TRUE(a->occupied_bounds().isApprox(a->changed_region().boxes[0]));
  EXPECT_EQ(a->changed_region().filled.size(), 1u);  // an obstacle that came fills its bounds.
  EXPECT_TRUE(a->changed_region().freed.empty());
  const auto b = WorldSnapshot::Build(std::nullopt, scene, {}, a.get());
  EXPECT_TRUE(b->changed_region().boxes.empty());
  const auto c = WorldSnapshot::Build(std::nullopt, {}, {}, b.get());
  EXPECT_EQ(c->changed_region().boxes.size(), 1u);
  EXPECT_EQ(c->changed_region().freed.size(), 1u);  // and one that went frees them.
  EXPECT_TRUE(c->changed_region().filled.empty());
  EXPECT_TRUE(c->occupied_bounds().isEmpty());
}

TEST(WorldSnapshot, RejectsBadOptions) {
  SnapshotOptions bad;
  bad.occupancy_threshold = 1.0;
  EXPECT_THROW(
      {
        try {
          WorldState state(bad);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("occupancy threshold 1.000000 out of range (0, 1)"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      std::invalid_argument);
  SnapshotOptions negative;
  negative.clearance_margin = -0.1;
  EXPECT_THROW(WorldSnapshot::Build(std::nullopt, {}, negative, nullptr), std::invalid_argument);
}

// One decode, one snapshot per variant: each with its own clearance (metres and voxels of the
// map in force) and unknown space, all of one version.
TEST(WorldState, BuildsOneSnapshotPerVariant) {
  SnapshotOptions one_voxel;
  one_voxel.clearance_voxels = 1.0;
  one_voxel.clearance_margin_voxels = 1.5;
  one_voxel.unknown_is_occupied = true;
  SnapshotOptions metres;
  metres.clearance = 0.05;
  metres.clearance_margin = 0.09;
  WorldState state({one_voxel, metres}, {});
  ASSERT_EQ(state.num_variants(), 2u);
  const WorldState::UpdateResult r = state.UpdateMap(Geb079());
  ASSERT_TRUE(r.accepted) << r.error;
  const auto a = state.current(0), b = state.current(1);
  EXPECT_EQ(a->version(), b->version());
  EXPECT_DOUBLE_EQ(a->clearance(), 0.08);
  EXPECT_DOUBLE_EQ(a->clearance_margin(), 0.12);
  EXPECT_TRUE(a->unknown_is_occupied());
  EXPECT_DOUBLE_EQ(b->clearance(), 0.05);
  EXPECT_DOUBLE_EQ(b->clearance_margin(), 0.09);
  EXPECT_FALSE(b->unknown_is_occupied());
  // Unknown space counted: far more obstacle voxels than the map's occupied leaves.
  EXPECT_GT(a->num_occupied_voxels(), 2 * b->num_occupied_voxels());
}

TEST(WorldState, VersionsIncreaseAndFailuresKeepTheSnapshot) {
  WorldState state;
  EXPECT_EQ(state.current()->version(), 0u);
  EXPECT_EQ(state.UpdateFromFile(kGeb079).version, 1u);
  const auto one = state.current();
  const WorldState::UpdateResult bad = state.UpdateFromMessage("OcTree", 0.08, true, "\x03");
  EXPECT_FALSE(bad.accepted);
  EXPECT_EQ(state.current(), one);
  BoxObstacle box;
  box.size = Eigen::Vector3d::Constant(0.5);
  Scene scene;
  scene.boxes.push_back(box);
  const WorldState::UpdateResult with_box = state.SetObstacles(scene);
  EXPECT_TRUE(with_box.accepted);
  EXPECT_EQ(with_box.version, 2u);
  EXPECT_EQ(state.current()->map()->shared_octree(), one->map()->shared_octree());
  EXPECT_EQ(state.current()->changed_region().boxes.size(), 1u);
  // A mesh obstacle under a margin becomes voxels; beyond OctoMap's key range it is refused and
  // the snapshot in force stays.
  auto triangle = std::make_shared<planner::Shape>();
  triangle->vertices = {{1e9, 0, 0}, {1e9 + 1, 0, 0}, {1e9, 1, 0}};
  triangle->triangles = {{0, 1, 2}};
  triangle->UpdateBounds();
  WorldState margin_state(SnapshotOptions{0.5, 0.1});
  Scene far;
  far.meshes.push_back({triangle, planner::Pose::Identity()});
  const WorldState::UpdateResult refused = margin_state.SetObstacles(far);
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.error.find("beyond the map's range"), std::string::npos) << refused.error;
  EXPECT_EQ(margin_state.current()->version(), 0u);
}

}  // namespace
}  // namespace deformd::perception
