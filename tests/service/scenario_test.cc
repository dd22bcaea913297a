// The shipped scenarios end to end: scenario file, library (built once per test binary into a
// temporary cache), rasterised OctoMap, FCL checker, roadmap, independent validator; and the
// refusals a user sees from a bad scenario or from deformctl plan-offline.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "deformd/perception/collision_checker.h"
#include "deformd/planner/validation/path_validator.h"
#include "deformd/service/scenario_file.h"
#include "deformd/service/scenario_run.h"

namespace deformd::service {
namespace {

std::string Scenarios() { return std::string(DEFORMD_SOURCE_DIR) + "/deploy/scenarios/"; }

// One library per object for the whole test binary, built into a temporary cache.
const ScenarioLibrary& Library(const Scenario& s) {
  static std::map<std::string, std::unique_ptr<ScenarioLibrary>>* libraries = [] {
    setenv("DEFORMD_CACHE_DIR", (::testing::TempDir() + "/deformd-cache").c_str(), 1);
    return new std::map<std::string, std::unique_ptr<ScenarioLibrary>>();
  }();
  std::unique_ptr<ScenarioLibrary>& lib = (*libraries)[s.object_file];
  if (!lib) lib = std::make_unique<ScenarioLibrary>(ObtainLibrary(s, std::nullopt));
  return *lib;
}

// Every shipped scenario (one cached library per object serves them).
class ShippedScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedScenario, IsSolvedForTenSeedsAndEveryPathValidates) {
  const Scenario s = LoadScenario(Scenarios() + GetParam() + ".yaml");
  const ScenarioLibrary& lib = Library(s);
  const auto world = BuildScenarioWorld(s);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    planner::RoadmapPlanner planner(*lib.library, s.bounds, s.roadmap, s.resolution, seed);
    const planner::PlanResult r = planner.Plan(ScenarioQuery(s), checker);
    ASSERT_TRUE(r.solved()) << "seed " << seed << ": " << r.message;
    const planner::ValidationReport v =
        planner::ValidatePath(r.path, lib.library->model(), checker, s.bounds.workspace);
    EXPECT_TRUE(v.valid) << "seed " << seed << ": " << v.reason;
    EXPECT_GT(r.stats.distinct_deformations, 1) << "seed " << seed;
  }
}

// What "needs deformation" can be shown as: a rigid roadmap (one deformation, the start's) spends
// the scenario's whole collision-check budget, the budget the deformable planner solves it in, and
// finds no path. A rigid path beyond that budget is not ruled out.
TEST_P(ShippedScenario, HasNoRigidPathWithinTheCheckBudgetThatSolvesIt) {
  const Scenario s = LoadScenario(Scenarios() + GetParam() + ".yaml");
  const ScenarioLibrary& lib = Library(s);
  const auto world = BuildScenarioWorld(s);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  planner::RoadmapOptions rigid = s.roadmap;
  rigid.rigid = true;
  planner::RoadmapPlanner planner(*lib.library, s.bounds, rigid, s.resolution, s.seed);
  planner::PlanQuery q = ScenarioQuery(s);
  q.budget.max_new_nodes = q.budget.max_nodes;  // the checks are the budget it must spend.
  q.budget.max_new_edges = std::numeric_limits<std::size_t>::max();
  const planner::PlanResult r = planner.Plan(q, checker);
  EXPECT_EQ(r.status, planner::PlanStatus::kNoPath) << r.message;
  if (s.bounds.origin.min() == s.bounds.origin.max() && s.roadmap.placements_per_deformation == 1) {
    // The pipe's fixed end (§5.3) leaves a rigid pipe one configuration, its start: nothing to
    // spend a budget on, and no path, since the goal is another deformation.
    EXPECT_LE(r.stats.nodes, 2u) << r.message;
  } else {
    EXPECT_GE(r.stats.collision_checks, s.budget.max_collision_checks);
  }
}

// The map changed in a few balls (radius 3 voxels) around random points of the roadmap's checked
// shapes: in each ball every voxel flips with probability 1/2 (occupied -> free, free or unknown ->
// occupied), so the change frees voxels that blocked items collided with and fills voxels next to
// free items.
// No voxel is filled within `keep_clear` (boxes in W: the query's ends), so the query stays valid.
perception::OccupancyMap ChangeAroundRoadmap(const perception::OccupancyMap& map,
                                             const planner::RoadmapPlanner& roadmap,
                                             const std::vector<planner::Box3>& keep_clear,
                                             std::uint64_t seed) {
  auto tree = std::make_shared<octomap::OcTree>(map.octree());
  std::mt19937_64 rng(seed);
  std::vector<std::uint32_t> checked;
  for (std::uint32_t n = 0; n < roadmap.num_nodes(); ++n) {
    if (roadmap.nodes()[n].state != planner::RoadmapPlanner::CheckState::kUnchecked) {
      checked.push_back(n);
    }
  }
  // Occupied voxels in reach of the workspace: centres of the balls that free as well as fill.
  const double res = map.resolution();
  const planner::Box3& ws = roadmap.bounds().workspace;
  std::vector<Eigen::Vector3d> occupied;
  for (auto it = tree->begin_leafs_bbx(
           octomap::point3d(ws.min().x() - 3 * res, ws.min().y() - 3 * res, ws.min().z() - 3 * res),
           octomap::point3d(ws.max().x() + 3 * res, ws.max().y() + 3 * res,
                            ws.max().z() + 3 * res));
       it != tree->end_leafs_bbx(); ++it) {
    if (tree->isNodeOccupied(*it)) occupied.emplace_back(it.getX(), it.getY(), it.getZ());
  }
  for (int ball = 0; ball < 6 && !checked.empty() && !occupied.empty(); ++ball) {
    const auto& node = roadmap.nodes()[checked[rng() % checked.size()]];
    const planner::Shape& shape = roadmap.deformations().at(node.deformation).shape;
    const Eigen::Vector3d c = ball % 2 == 0
                                  ? node.X_WO * shape.vertices[rng() % shape.vertices.size()]
                                  : occupied[rng() % occupied.size()];
    for (int z = -3; z <= 3; ++z) {
      for (int y = -3; y <= 3; ++y) {
        for (int x = -3; x <= 3; ++x) {
          if (x * x + y * y + z * z > 9 || rng() % 2 == 0) continue;
          const Eigen::Vector3d p = c + res * Eigen::Vector3d(x, y, z);
          const octomap::OcTreeKey key = tree->coordToKey(p.x(), p.y(), p.z());
          const octomap::OcTreeNode* v = tree->search(key);
          const bool occupied = v && tree->isNodeOccupied(v);
          bool clear = false;
          for (const planner::Box3& b : keep_clear) clear = clear || b.contains(p);
          if (!occupied && clear) continue;
          tree->setNodeValue(
              key, occupied ? tree->getClampingThresMinLog() : tree->getClampingThresMaxLog());
        }
      }
    }
  }
  tree->updateInnerOccupancy();
  return perception::OccupancyMap(tree, "OcTree");
}

// Repair is exact: after random fills and frees (several seeds) of a shipped scenario's map,
// every node and edge the repaired roadmap calls free or blocked is what a check from scratch on
// the new map says, before and after the repaired query, whose path validates. The roadmap goes
// through Save and Load first, as a service's saved roadmap does (witnesses included).
// With `with_checker`, ApplyChange is given the new map's checker and resolves what it can against
// it (the filled part of the map for free items) instead of re-opening it.
void ExpectRepairMatchesChecksFromScratch(const char* scenario, bool with_checker) {
  const Scenario s = LoadScenario(Scenarios() + scenario + ".yaml");
  const ScenarioLibrary& lib = Library(s);
  const auto world = BuildScenarioWorld(s);
  auto cache = std::make_shared<perception::ShapeBvhCache>();
  const perception::WorldCollisionChecker checker(world, cache);
  planner::RoadmapPlanner planner(*lib.library, s.bounds, s.roadmap, s.resolution, 1);
  ASSERT_TRUE(planner.Plan(ScenarioQuery(s), checker).solved());
  // One file per variant: ctest runs them in parallel.
  const std::string saved = ::testing::TempDir() + "/" + s.name +
                            (with_checker ? "-repair-checker.roadmap" : "-repair.roadmap");
  planner.Save(saved);
  using State = planner::RoadmapPlanner::CheckState;
  // The shapes at the query's ends (the roadmap's nodes placed there), grown by 3 voxels.
  const planner::PlanQuery query = ScenarioQuery(s);
  std::vector<planner::Box3> ends;
  for (const auto& node : planner.nodes()) {
    if (!node.X_WO.isApprox(query.start_X_WO, 1e-12) &&
        !node.X_WO.isApprox(query.goal_X_WO, 1e-12)) {
      continue;
    }
    planner::Box3 b;
    for (const auto& v : planner.deformations().at(node.deformation).shape.vertices) {
      b.extend(node.X_WO * v);
    }
    ends.emplace_back(b.min().array() - 3 * s.resolution, b.max().array() + 3 * s.resolution);
  }
  ASSERT_FALSE(ends.empty());
  std::size_t compared = 0, reopened = 0, resolved = 0, blocked_kept = 0, free_kept = 0, solved = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto world2 = perception::WorldSnapshot::Build(
        ChangeAroundRoadmap(*world->map(), planner, ends, seed), {}, world->options(), world.get());
    ASSERT_FALSE(world2->changed_region().filled.empty());
    ASSERT_FALSE(world2->changed_region().freed.empty());
    const perception::WorldCollisionChecker checker2(world2, cache);
    auto repaired = planner::RoadmapPlanner::Load(saved, *lib.library, s.bounds, s.roadmap);
    const planner::ChangeReport report =
        with_checker ? repaired->ApplyChange(world2->changed_region(), checker2)
                     : repaired->ApplyChange(world2->changed_region());
    EXPECT_FALSE(report.full_reset);
    reopened += report.nodes_marked + report.edges_marked;
    resolved += report.nodes_resolved + report.edges_resolved;
    auto expect_exact = [&](const char* when) {
      for (std::uint32_t n = 0; n < repaired->num_nodes(); ++n) {
        const State state = repaired->nodes()[n].state;
        if (state == State::kUnchecked) continue;
        ++compared;
        ASSERT_EQ(state, repaired->CheckFromScratch(false, n, checker2))
            << when << ", seed " << seed << ": node " << n;
      }
      for (std::uint32_t e = 0; e < repaired->num_edges(); ++e) {
        const State state = repaired->edges()[e].state;
        if (state == State::kUnchecked) continue;
        ++compared;
        ASSERT_EQ(state, repaired->CheckFromScratch(true, e, checker2))
            << when << ", seed " << seed << ": edge " << e;
        (state == State::kBlocked ? blocked_kept : free_kept) += 1;
      }
    };
    expect_exact("after ApplyChange");
    planner::PlanQuery q = ScenarioQuery(s);
    q.budget.max_collision_checks = 3000;  // enough to repair; a walled-in query stops soon.
    const planner::PlanResult r = repaired->Plan(q, checker2);
    std::cout << "seed " << seed << ": " << report.nodes_marked << " nodes and "
              << report.edges_marked << " edges re-opened; repaired query " << r.message << " ("
              << r.stats.collision_checks << " checks)\n";
    if (r.solved()) {
      ++solved;
      const planner::ValidationReport v =
          planner::ValidatePath(r.path, lib.library->model(), checker2, s.bounds.workspace);
      EXPECT_TRUE(v.valid) << "seed " << seed << ": " << v.reason;
    }
    expect_exact("after the repaired query");
  }
  std::remove(saved.c_str());
  std::cout << compared << " states compared, " << reopened << " items re-opened, " << resolved
            << " resolved against the new map, " << blocked_kept << " blocked and " << free_kept
            << " free edges compared\n";
  if (with_checker) {
    // Decided against the new map: under a clearance, a freed voxel seldom frees a blocked item
    // (others stay within the margin), so every item the change touches may be resolved at once.
    EXPECT_GT(resolved, 0u);
  } else {
    EXPECT_GT(reopened, 0u);
    EXPECT_EQ(resolved, 0u);
  }
  EXPECT_GT(blocked_kept, 0u);
  EXPECT_GT(free_kept, 0u);
  EXPECT_GT(solved, 0u);  // at least one change leaves a way through
}

class RepairedScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(RepairedScenario, RepairAfterRandomChangesMatchesChecksFromScratch) {
  ExpectRepairMatchesChecksFromScratch(GetParam(), false);
}

TEST_P(RepairedScenario, RepairWithTheNewMapsCheckerMatchesChecksFromScratch) {
  ExpectRepairMatchesChecksFromScratch(GetParam(), true);
}

// The two plates whose roadmaps a test re-checks in a few seconds (plate-hinges keeps ~27,000
// checked items, pipe-base's plan takes seconds).
INSTANTIATE_TEST_SUITE_P(Plates, RepairedScenario, ::testing::Values("plate-u-hole", "ship-box"));

INSTANTIATE_TEST_SUITE_P(Plate, ShippedScenario, ::testing::Values("plate-u-hole", "plate-hinges"));
INSTANTIATE_TEST_SUITE_P(SplinePlate, ShippedScenario, ::testing::Values("ship-box"));
INSTANTIATE_TEST_SUITE_P(SpringPipe, ShippedScenario, ::testing::Values("pipe-base"));

std::string WriteVariant(const std::string& name, const std::string& from, const std::string& to) {
  std::ifstream in(Scenarios() + "plate-u-hole.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const auto at = yaml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  yaml.replace(at, from.size(), to);
  // Keep the object path valid from the temporary folder.
  const std::string object = "object: ../objects/paper-steel-plate.yaml";
  yaml.replace(
      yaml.find(object), object.size(),
      "object: " + std::string(DEFORMD_SOURCE_DIR) + "/deploy/objects/paper-steel-plate.yaml");
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream(path) << yaml;
  return path;
}

std::string Refusal(const std::string& path) {
  try {
    LoadScenario(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ScenarioTest, RefusesAWrongFieldNamingIt) {
  EXPECT_EQ(Refusal(WriteVariant("misspelt", "neighbors: 20", "neighbours: 20")),
            "scenario " + ::testing::TempDir() +
                "/misspelt.yaml: field 'planner.neighbours': unknown field");
  EXPECT_EQ(Refusal(WriteVariant("short-m", "start: {m: [0.5]", "start: {m: [0.5, 0.1]")),
            "scenario " + ::testing::TempDir() +
                "/short-m.yaml: field 'start.m': expected 1 value(s), got 2");
  EXPECT_EQ(Refusal(WriteVariant("bad-res", "resolution: 0.01", "resolution: -0.01")),
            "scenario " + ::testing::TempDir() +
                "/bad-res.yaml: field 'map.resolution': must be positive, got -0.01");
}

// deformd reads a scenario for its object and settings (ReadScenario: mesh files named, not read,
// so the daemon links no mesh reader); LoadScenario reads the meshes too and names the field of
// one it cannot read.
TEST(ScenarioTest, ReadScenarioNamesMeshFilesAndLoadScenarioReadsThem) {
  const std::string cube = ::testing::TempDir() + "/cube.obj";
  std::ofstream(cube) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\n"
                         "v 0 1 1\nf 1 2 3 4\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n"
                         "f 4 1 5 8\n";
  const std::string meshes = "obstacles:\n  meshes:\n    - {file: " + cube +
                             ", scale: 0.01, xyz: [0.2, 0.0, 0.05]}\n  boxes:";
  const std::string with_mesh = WriteVariant("with-mesh", "obstacles:\n  boxes:", meshes);
  const Scenario read = ReadScenario(with_mesh);
  ASSERT_EQ(read.mesh_files.size(), 1u);
  EXPECT_EQ(read.mesh_files[0].file, std::filesystem::path(cube).lexically_normal().string());
  EXPECT_EQ(read.mesh_files[0].scale, 0.01);
  EXPECT_TRUE(read.mesh_files[0].X_WM.translation().isApprox(Eigen::Vector3d(0.2, 0.0, 0.05)));
  EXPECT_TRUE(read.obstacles.meshes.empty());
  const Scenario loaded = LoadScenario(with_mesh);
  ASSERT_EQ(loaded.obstacles.meshes.size(), 1u);
  EXPECT_EQ(loaded.obstacles.meshes[0].mesh->vertices.size(), 8u);
  EXPECT_EQ(loaded.obstacles.meshes[0].mesh->triangles.size(), 12u);
  EXPECT_TRUE(
      loaded.obstacles.meshes[0].X_WM.translation().isApprox(Eigen::Vector3d(0.2, 0.0, 0.05)));
  EXPECT_EQ(loaded.obstacles.boxes.size(), read.obstacles.boxes.size());

  const std::string missing = WriteVariant(
      "missing-mesh", "obstacles:\n  boxes:",
      "obstacles:\n  meshes:\n    - {file: /nonexistent/mesh.stl, xyz: [0, 0, 0]}\n  boxes:");
  EXPECT_EQ(ReadScenario(missing).mesh_files.size(), 1u);
  const std::string refusal = Refusal(missing);
  EXPECT_EQ(refusal.rfind("scenario " + missing +
                              ": field 'obstacles.meshes[0].file': cannot read the mesh "
                              "'/nonexistent/mesh.stl'",
                          0),
            0u)
      << refusal;
}

// The pipe's fixed end holds it at one placement (§5.3): the origin box may be a single point,
// never a box whose max is below its min.
TEST(ScenarioTest, PipeBaseHoldsTheObjectAtTheBasesOnePlacement) {
  const Scenario s = LoadScenario(Scenarios() + "pipe-base.yaml");
  EXPECT_EQ(s.bounds.origin.min(), s.bounds.origin.max());
  EXPECT_TRUE(s.start.X_WO.translation().isApprox(s.bounds.origin.min()));
  EXPECT_TRUE(s.goal.X_WO.translation().isApprox(s.bounds.origin.min()));
  EXPECT_EQ(s.roadmap.placements_per_deformation, 1);
  EXPECT_EQ(Refusal(WriteVariant("origin-inverted", "origin: {min: [-0.3, -0.25, 0.0]",
                                 "origin: {min: [-0.3, 0.3, 0.0]")),
            "scenario " + ::testing::TempDir() +
                "/origin-inverted.yaml: field 'placements.origin.max': a max is below its min");
}

// deformctl plan-offline on a scenario whose start or goal is refused: its own message, exit 1.
int RunPlanOffline(const std::string& scenario, std::string* err) {
  const std::string out = ::testing::TempDir() + "/plan-offline.err";
  const std::string cmd = std::string(DEFORMCTL_BIN) + " plan-offline --scenario " + scenario +
                          " 2> " + out + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream text;
  text << in.rdbuf();
  *err = text.str();
  return WEXITSTATUS(status);
}

// Placement origins as a list of boxes (e.g. a corridor and a room): origins in their union, the
// covering box theirs; the single-box form unchanged; an empty list or a bad box refused naming it.
TEST(ScenarioTest, PlacementOriginMayBeAListOfBoxes) {
  const std::string one = "origin: {min: [-0.3, -0.25, 0.0], max: [-0.1, 0.25, 0.12]}";
  const Scenario single = LoadScenario(Scenarios() + "plate-u-hole.yaml");
  EXPECT_TRUE(single.bounds.origin_boxes.empty());
  EXPECT_TRUE(single.bounds.origin.isApprox(
      planner::Box3(Eigen::Vector3d(-0.3, -0.25, 0.0), Eigen::Vector3d(-0.1, 0.25, 0.12))));
  const Scenario two = LoadScenario(
      WriteVariant("origin-list", one,
                   "origin:\n    - {min: [-0.3, -0.25, 0.0], max: [-0.1, -0.05, 0.12]}\n"
                   "    - {min: [-0.3, 0.05, 0.02], max: [-0.2, 0.25, 0.1]}"));
  ASSERT_EQ(two.bounds.origin_boxes.size(), 2u);
  EXPECT_TRUE(two.bounds.origin_boxes[1].isApprox(
      planner::Box3(Eigen::Vector3d(-0.3, 0.05, 0.02), Eigen::Vector3d(-0.2, 0.25, 0.1))));
  EXPECT_TRUE(two.bounds.origin.isApprox(
      planner::Box3(Eigen::Vector3d(-0.3, -0.25, 0.0), Eigen::Vector3d(-0.1, 0.25, 0.12))));
  EXPECT_TRUE(two.bounds.ContainsOrigin(Eigen::Vector3d(-0.2, -0.1, 0.06)));
  EXPECT_TRUE(two.bounds.ContainsOrigin(Eigen::Vector3d(-0.25, 0.1, 0.06)));
  EXPECT_FALSE(two.bounds.ContainsOrigin(Eigen::Vector3d(-0.2, 0.0, 0.06)));   // between them
  EXPECT_FALSE(two.bounds.ContainsOrigin(Eigen::Vector3d(-0.15, 0.1, 0.06)));  // covered only
  EXPECT_EQ(Refusal(WriteVariant("origin-empty-list", one, "origin: []")),
            "scenario " + ::testing::TempDir() +
                "/origin-empty-list.yaml: field 'placements.origin': expected a box or a list of "
                "boxes, got []");
  EXPECT_EQ(Refusal(WriteVariant("origin-list-inverted", one,
                                 "origin: [{min: [-0.3, -0.25, 0.0], max: [-0.1, -0.05, 0.12]}, "
                                 "{min: [-0.3, 0.3, 0.0], max: [-0.1, 0.25, 0.12]}]")),
            "scenario " + ::testing::TempDir() +
                "/origin-list-inverted.yaml: field 'placements.origin[1].max': a max is below its "
                "min");
  EXPECT_EQ(Refusal(WriteVariant("origin-list-misspelt", one,
                                 "origin: [{min: [-0.3, -0.25, 0.0], maks: [-0.1, -0.05, 0.12]}]")),
            "scenario " + ::testing::TempDir() +
                "/origin-list-misspelt.yaml: field 'placements.origin[0].max': missing");
}

// The steel plate on the real scan geb079: corridor to room through a doorway, solved and
// validated with the default clearance (one voxel, 0.08 m) and with 0.05 m, the measured least
// clearance at least the bound; a goal in space the sensor never observed is refused as such.
TEST(ScenarioTest, Geb079PlatePassesTheDoorwayWithClearanceAndRefusesUnobservedGoals) {
  Scenario s = LoadScenario(Scenarios() + "geb079-plate.yaml");
  ASSERT_TRUE(s.map.has_value());
  EXPECT_DOUBLE_EQ(s.resolution, 0.08);
  const ScenarioLibrary& lib = Library(s);
  for (const double clearance : {0.08, 0.05}) {
    s.clearance = clearance;
    const auto world = BuildScenarioWorld(s);
    EXPECT_DOUBLE_EQ(world->clearance(), clearance);
    const perception::WorldCollisionChecker checker(world,
                                                    std::make_shared<perception::ShapeBvhCache>());
    planner::RoadmapPlanner planner(*lib.library, s.bounds, s.roadmap, s.resolution, s.seed);
    const planner::PlanResult r = planner.Plan(ScenarioQuery(s), checker);
    ASSERT_TRUE(r.solved()) << "clearance " << clearance << ": " << r.message;
    const planner::ValidationReport v =
        planner::ValidatePath(r.path, lib.library->model(), checker, s.bounds.workspace);
    EXPECT_TRUE(v.valid) << v.reason;
    EXPECT_EQ(v.clearance_m, clearance);
    EXPECT_GE(v.min_clearance_m, clearance);
    // The path passes the doorway's wall (y in [-1.6, -1.28]).
    EXPECT_GT(r.path.front().X_WO.translation().y(), -1.28);
    EXPECT_LT(r.path.back().X_WO.translation().y(), -1.6);
  }
  // Behind the room's east wall, at (3.9, -2.65, 0.7): no ray ever reached it.
  s.clearance.reset();
  Scenario wide = s;
  wide.bounds.workspace.max().x() = 4.2;
  const auto world = BuildScenarioWorld(wide);
  const perception::WorldCollisionChecker checker(world,
                                                  std::make_shared<perception::ShapeBvhCache>());
  planner::RoadmapPlanner planner(*lib.library, wide.bounds, wide.roadmap, wide.resolution, 1);
  planner::PlanQuery q = ScenarioQuery(wide);
  q.goal_X_WO.translation() = Eigen::Vector3d(3.9, -2.65, 0.7);
  const planner::PlanResult r = planner.Plan(q, checker);
  EXPECT_EQ(r.status, planner::PlanStatus::kInvalidGoal) << r.message;
  EXPECT_EQ(r.refusal, planner::EndRefusal::kInUnknownSpace) << r.message;
  EXPECT_NE(r.message.find("goal the object is in space the map does not know"), std::string::npos)
      << r.message;
}

TEST(ScenarioTest, PlanOfflineRefusesBadStartsAndGoalsWithTheirOwnMessage) {
  Library(LoadScenario(Scenarios() + "plate-u-hole.yaml"));  // the cache the command reuses.
  std::string err;
  EXPECT_EQ(RunPlanOffline(WriteVariant("in-wall", "start: {m: [0.5], xyz: [-0.25, -0.2, 0.1]",
                                        "start: {m: [0.5], xyz: [-0.25, -0.05, 0.1]"),
                           &err),
            1);
  EXPECT_NE(err.find("deformctl: error: start the object is in collision with the world there: it "
                     "meets the occupied voxel centred at ("),
            std::string::npos)
      << err;
  EXPECT_EQ(RunPlanOffline(WriteVariant("too-bent", "goal: {m: [0.5]", "goal: {m: [0.351]"), &err),
            1);
  EXPECT_NE(err.find("deformctl: error: goal its equilibrium is beyond the elastic limit"),
            std::string::npos)
      << err;
  EXPECT_EQ(
      RunPlanOffline(WriteVariant("out-of-range", "goal: {m: [0.5]", "goal: {m: [0.7]"), &err), 1);
  EXPECT_EQ(err, "deformctl: error: goal constraint 'd' = 0.7 m is beyond its range [0.35, 0.5]\n");
  EXPECT_EQ(RunPlanOffline(WriteVariant("misspelt2", "walk_steps: 20", "walk_stepz: 20"), &err), 1);
  EXPECT_NE(err.find("field 'planner.walk_stepz': unknown field"), std::string::npos) << err;
}

}  // namespace
}  // namespace deformd::service
