// The workspace roadmap: grown with no map, every item free with its cells (or broken); a map it
// has never seen applied as a change re-opens exactly what that map may block, and the file is
// refused, with the reason, for another library, other bounds, or when damaged.
#include "deformd/planner/roadmap/workspace_roadmap.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "box_world.h"
#include "deformd/planner/library/deformation_library.h"
#include "deformd/planner/mechanics/object_spec.h"
#include "deformd/planner/validation/path_validator.h"
#include "roadmap_fixtures.h"

namespace deformd::planner {
namespace {

using testing::BoxWorld;
using testing::DoorwayBounds;
using testing::DoorwayOptions;
using testing::ThroughTheDoorway;
using State = RoadmapPlanner::CheckState;

constexpr double kResolution = 0.01;

const DeformationLibrary& SmallPlateLibrary(int samples = 12) {
  return testing::PaperPlateLibrary(samples, 4);
}

// Two halves of a low room joined by a doorway (x = 0, |y| < 0.2).
BoxWorld DoorwayWorld(std::uint64_t version) {
  return BoxWorld(testing::DoorwayWalls(), kResolution, version);
}

std::unique_ptr<RoadmapPlanner> Grown(std::size_t nodes, WorkspaceGrowthSummary* summary) {
  auto roadmap = std::make_unique<RoadmapPlanner>(SmallPlateLibrary(), DoorwayBounds(),
                                                  DoorwayOptions(), kResolution, 3);
  WorkspaceGrowth growth;
  growth.target_nodes = nodes;
  *summary = GrowWorkspaceRoadmap(*roadmap, growth);
  return roadmap;
}

const std::string& SavedRoadmap() {
  static const std::string path = [] {
    WorkspaceGrowthSummary summary;
    auto roadmap = Grown(300, &summary);
    const std::string p = ::testing::TempDir() + "/doorway.workspace.roadmap";
    SaveWorkspaceRoadmap(*roadmap, SmallPlateLibrary(), p, "doorway test", summary.seconds);
    return p;
  }();
  return path;
}

std::string LoadError(const std::string& path, const DeformationLibrary& library,
                      const PlacementBounds& bounds) {
  try {
    LoadWorkspaceRoadmap(path, library, bounds, DoorwayOptions());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(WorkspaceRoadmapTest, GrowsWithNoMapEveryItemFreeWithItsCellsOrBroken) {
  WorkspaceGrowthSummary summary;
  const auto roadmap = Grown(300, &summary);
  EXPECT_GE(roadmap->num_nodes(), 300u);
  EXPECT_EQ(summary.nodes, roadmap->num_nodes());
  EXPECT_EQ(summary.free_nodes + summary.broken_nodes, summary.nodes);
  EXPECT_EQ(summary.free_edges + summary.broken_edges, summary.edges);
  EXPECT_GT(summary.free_edges, summary.nodes);
  for (std::uint32_t n = 0; n < roadmap->num_nodes(); ++n) {
    const State state = roadmap->nodes()[n].state;
    ASSERT_NE(state, State::kUnchecked) << "node " << n;
    if (state == State::kFree) {
      EXPECT_FALSE(roadmap->cells().cells_of(ItemId::Node(n).Dense()).empty()) << "node " << n;
    }
  }
  for (std::uint32_t e = 0; e < roadmap->num_edges(); ++e) {
    const auto& edge = roadmap->edges()[e];
    ASSERT_NE(edge.state, State::kUnchecked) << "edge " << e;
    if (edge.state == State::kFree) {
      EXPECT_FALSE(roadmap->cells().cells_of(ItemId::Edge(e).Dense()).empty()) << "edge " << e;
    } else {
      EXPECT_TRUE(edge.broken) << "edge " << e << " is blocked in an empty world";
    }
  }
}

TEST(WorkspaceRoadmapTest, GrowthStopsAtTheMemoryBound) {
  auto roadmap = std::make_unique<RoadmapPlanner>(SmallPlateLibrary(), DoorwayBounds(),
                                                  DoorwayOptions(), kResolution, 3);
  WorkspaceGrowth growth;
  growth.target_nodes = 100000;
  growth.max_memory_bytes = std::size_t{4} << 20;
  const WorkspaceGrowthSummary summary = GrowWorkspaceRoadmap(*roadmap, growth);
  EXPECT_LE(roadmap->MemoryEstimate().total(), growth.max_memory_bytes);
  EXPECT_EQ(summary.memory_bytes, roadmap->MemoryEstimate().total());
  EXPECT_LT(roadmap->num_nodes(), 100000u);
}

TEST(WorkspaceRoadmapTest, ANeverSeenMapReopensWhatItMayBlockAndThePlanIsValid) {
  WorkspaceRoadmapInfo info;
  auto roadmap = LoadWorkspaceRoadmap(SavedRoadmap(), SmallPlateLibrary(), DoorwayBounds(),
                                      DoorwayOptions(), &info);
  EXPECT_EQ(info.source, "doorway test");
  EXPECT_EQ(info.library_hash, LibraryContentHash(SmallPlateLibrary()));
  const BoxWorld world = DoorwayWorld(roadmap->map_version() + 1);
  // The change from the empty map: the world's boxes, without sides (cells decide).
  ChangedRegion change;
  change.from_version = roadmap->map_version();
  change.to_version = world.version();
  change.boxes = world.boxes();
  const ChangeReport report = roadmap->ApplyChange(change);
  EXPECT_FALSE(report.full_reset);
  EXPECT_GT(report.nodes_marked + report.edges_marked, 0u);
  EXPECT_LT(report.nodes_marked, roadmap->num_nodes());  // the doorway's far side stays free.
  // Every state that stands holds in the new map, as checking it from nothing says.
  for (std::uint32_t n = 0; n < roadmap->num_nodes(); ++n) {
    const State state = roadmap->nodes()[n].state;
    if (state == State::kUnchecked) continue;
    ASSERT_EQ(state, roadmap->CheckFromScratch(false, n, world)) << "node " << n;
  }
  for (std::uint32_t e = 0; e < roadmap->num_edges(); ++e) {
    const State state = roadmap->edges()[e].state;
    if (state == State::kUnchecked) continue;
    ASSERT_EQ(state, roadmap->CheckFromScratch(true, e, world)) << "edge " << e;
  }
  const std::size_t nodes_before = roadmap->num_nodes();
  const PlanResult result = roadmap->Plan(ThroughTheDoorway(), world);
  ASSERT_TRUE(result.solved()) << result.message;
  EXPECT_EQ(result.stats.growth_rounds, 0u) << "the workspace roadmap answered without growth";
  // The query's ends alone: each, and a node of each library deformation it is joined to there.
  EXPECT_LE(roadmap->num_nodes(),
            nodes_before + 2 * (1 + static_cast<std::size_t>(DoorwayOptions().query_connections)));
  const ValidationReport valid =
      ValidatePath(result.path, SmallPlateLibrary().model(), world, DoorwayBounds().workspace);
  EXPECT_TRUE(valid.valid) << valid.reason;
}

TEST(WorkspaceRoadmapTest, RefusesAnotherLibrary) {
  const std::string error = LoadError(SavedRoadmap(), SmallPlateLibrary(13), DoorwayBounds());
  EXPECT_NE(error.find("workspace roadmap " + SavedRoadmap() + " refused: "), std::string::npos)
      << error;
  EXPECT_NE(error.find("another deformation library"), std::string::npos) << error;
}

TEST(WorkspaceRoadmapTest, RefusesOtherBounds) {
  PlacementBounds other = DoorwayBounds();
  other.origin = Box3(Eigen::Vector3d(-1.0, -0.4, 0.05), Eigen::Vector3d(0.6, 0.4, 0.15));
  const std::string error = LoadError(SavedRoadmap(), SmallPlateLibrary(), other);
  EXPECT_NE(error.find("refused: made for other placement bounds"), std::string::npos) << error;
}

TEST(WorkspaceRoadmapTest, RefusesACorruptOrTruncatedFile) {
  std::ifstream in(SavedRoadmap(), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 1000u);
  const std::string corrupt = ::testing::TempDir() + "/doorway.corrupt.roadmap";
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x5a);
  std::ofstream(corrupt, std::ios::binary) << flipped;
  EXPECT_NE(LoadError(corrupt, SmallPlateLibrary(), DoorwayBounds())
                .find("workspace roadmap " + corrupt + " refused: corrupt (checksum mismatch)"),
            std::string::npos);
  const std::string cut = ::testing::TempDir() + "/doorway.cut.roadmap";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  EXPECT_NE(LoadError(cut, SmallPlateLibrary(), DoorwayBounds()).find("refused: truncated"),
            std::string::npos);
}

TEST(WorkspaceRoadmapTest, RefusesARoadmapSavedWithAMap) {
  WorkspaceGrowthSummary summary;
  auto roadmap = Grown(50, &summary);
  const std::string path = ::testing::TempDir() + "/doorway.with-map.roadmap";
  roadmap->Save(path, "# a map\n");
  const std::string error = LoadError(path, SmallPlateLibrary(), DoorwayBounds());
  EXPECT_NE(error.find("refused: it is a roadmap saved with a map, not a workspace roadmap"),
            std::string::npos)
      << error;
}

}  // namespace
}  // namespace deformd::planner
