// Perception micro benchmarks: decode plus snapshot of geb079 and of a 1 MB map, one
// collision check of a 1,000-triangle plate against geb079, and the changed region of a 1 %
// change against rebuilding the snapshot. Run with --benchmark_repetitions=N for medians.
#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "deformd/perception/collision_checker.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/world_snapshot.h"
#include "plate_shape.h"

namespace deformd::perception {
namespace {

const std::string& Geb079Bytes() {
  static const std::string bytes = [] {
    std::ifstream in(DEFORMD_DATA_DIR "/octomap/geb079.bt", std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    if (s.str().empty()) throw std::runtime_error("cannot read geb079.bt");
    return s.str();
  }();
  return bytes;
}

const OccupancyMap& Geb079() {
  static const OccupancyMap map = *DecodeOctomapFile(Geb079Bytes()).map;
  return map;
}

// About 1 MB of .bt: geb079 five times side by side, 40 m apart.
const std::string& MegabyteBytes() {
  static const std::string bytes = [] {
    auto tree = std::make_shared<octomap::OcTree>(Geb079().resolution());
    const octomap::OcTree& source = Geb079().octree();
    const double res = source.getResolution();
    for (int copy = 0; copy < 5; ++copy) {
      for (auto it = source.begin_leafs(); it != source.end_leafs(); ++it) {
        const int n = 1 << (16 - it.getDepth());
        const octomap::OcTreeKey k = it.getIndexKey();
        for (int dx = 0; dx < n; ++dx) {
          for (int dy = 0; dy < n; ++dy) {
            for (int dz = 0; dz < n; ++dz) {
              const octomap::OcTreeKey key(static_cast<octomap::key_type>(k[0] + dx + copy * 500),
                                           static_cast<octomap::key_type>(k[1] + dy),
                                           static_cast<octomap::key_type>(k[2] + dz));
              tree->setNodeValue(key, it->getLogOdds(), true);
            }
          }
        }
      }
    }
    (void)res;
    tree->updateInnerOccupancy();
    tree->prune();
    return EncodeOctomapBtFile(OccupancyMap(tree, "OcTree"));
  }();
  return bytes;
}

void DecodeAndSnapshot(benchmark::State& state, const std::string& bytes) {
  for (auto _ : state) {
    DecodeResult decoded = DecodeOctomapFile(bytes);
    if (!decoded.ok()) state.SkipWithError(decoded.error.c_str());
    auto snapshot = WorldSnapshot::Build(std::move(decoded.map), {}, {}, nullptr);
    benchmark::DoNotOptimize(snapshot);
  }
  state.counters["bytes"] = static_cast<double>(bytes.size());
}

void BM_DecodeAndSnapshotGeb079(benchmark::State& state) {
  DecodeAndSnapshot(state, Geb079Bytes());
}
BENCHMARK(BM_DecodeAndSnapshotGeb079)->Unit(benchmark::kMillisecond);

void BM_DecodeAndSnapshot1MB(benchmark::State& state) { DecodeAndSnapshot(state, MegabyteBytes()); }
BENCHMARK(BM_DecodeAndSnapshot1MB)->Unit(benchmark::kMillisecond);

void BM_DecodeOnlyGeb079(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(DecodeOctomapFile(Geb079Bytes()));
}
BENCHMARK(BM_DecodeOnlyGeb079)->Unit(benchmark::kMillisecond);

// Poses of the plate inside geb079's occupied bounds: 0 mixed, 1 free only, 2 colliding only.
void BM_CollisionCheckGeb079(benchmark::State& state) {
  static const auto world = WorldSnapshot::Build(Geb079(), {}, {}, nullptr);
  static const planner::Shape plate = testing::CurvedPlate();
  const WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0, 1);
  const planner::Box3& b = world->map_occupied_bounds();
  std::vector<planner::Pose, Eigen::aligned_allocator<planner::Pose>> poses;
  int collisions = 0;
  while (poses.size() < 1024) {
    planner::Pose X = planner::Pose::Identity();
    X.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    for (int a = 0; a < 3; ++a) X.translation()[a] = b.min()[a] + u(rng) * b.sizes()[a];
    const bool hit = checker.InCollision(1, plate, X);
    if (state.range(0) == 1 && hit) continue;
    if (state.range(0) == 2 && !hit) continue;
    collisions += hit;
    poses.push_back(X);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(checker.InCollision(1, plate, poses[i++ & 1023]));
  }
  state.counters["collision_share"] = collisions / 1024.0;
}
BENCHMARK(BM_CollisionCheckGeb079)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

// geb079 and a copy in which 1 % of the occupied leaf voxels were set free and as many free
// voxels set occupied.
struct OnePercent {
  std::shared_ptr<const WorldSnapshot> before, after;
  OccupancyMap changed_map;
};
const OnePercent& OnePercentChange() {
  static const OnePercent change = [] {
    const octomap::OcTree& original = Geb079().octree();
    auto copy = std::make_shared<octomap::OcTree>(original);
    std::vector<octomap::OcTreeKey> occupied, free;
    for (auto it = original.begin_leafs(); it != original.end_leafs(); ++it) {
      if (it.getDepth() != 16) continue;
      (original.isNodeOccupied(*it) ? occupied : free).push_back(it.getKey());
    }
    std::mt19937 rng(2);
    const std::size_t k = occupied.size() / 100;
    for (std::size_t i = 0; i < k; ++i) {
      copy->setNodeValue(occupied[rng() % occupied.size()], copy->getClampingThresMinLog());
      copy->setNodeValue(free[rng() % free.size()], copy->getClampingThresMaxLog());
    }
    OnePercent c{WorldSnapshot::Build(Geb079(), {}, {}, nullptr), nullptr,
                 OccupancyMap(copy, "OcTree")};
    c.after = WorldSnapshot::Build(c.changed_map, {}, {}, c.before.get());
    return c;
  }();
  return change;
}

void BM_ChangedRegion1Percent(benchmark::State& state) {
  const OnePercent& c = OnePercentChange();
  std::size_t boxes = 0;
  for (auto _ : state) {
    const auto diff = SymmetricDifference(c.before->occupied_voxels(), c.after->occupied_voxels());
    const auto b = IntervalsToBoxes(diff, c.after->resolution());
    boxes = b.size();
    benchmark::DoNotOptimize(b);
  }
  state.counters["boxes"] = static_cast<double>(boxes);
}
BENCHMARK(BM_ChangedRegion1Percent)->Unit(benchmark::kMicrosecond);

void BM_SnapshotRebuild1Percent(benchmark::State& state) {
  const OnePercent& c = OnePercentChange();
  for (auto _ : state) {
    benchmark::DoNotOptimize(WorldSnapshot::Build(c.changed_map, {}, {}, c.before.get()));
  }
}
BENCHMARK(BM_SnapshotRebuild1Percent)->Unit(benchmark::kMicrosecond);

void BM_DecodeAndRebuild1Percent(benchmark::State& state) {
  const OnePercent& c = OnePercentChange();
  const std::string bytes = EncodeOctomapBtFile(c.changed_map);
  for (auto _ : state) {
    DecodeResult decoded = DecodeOctomapFile(bytes);
    benchmark::DoNotOptimize(WorldSnapshot::Build(std::move(decoded.map), {}, {}, c.before.get()));
  }
}
BENCHMARK(BM_DecodeAndRebuild1Percent)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace deformd::perception

BENCHMARK_MAIN();
