#include "deformd/perception/collision_checker.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <atomic>
#include <random>
#include <thread>

#include "allocation_counter.h"
#include "deformd/perception/octomap_decoder.h"
#include "deformd/perception/scene.h"
#include "plate_shape.h"

namespace deformd::perception {
namespace {

using testing::CurvedPlate;

const std::string kGeb079 = DEFORMD_DATA_DIR "/octomap/geb079.bt";

std::shared_ptr<const WorldSnapshot> Geb079World() {
  static const std::shared_ptr<const WorldSnapshot> world = [] {
    DecodeResult r = ReadOctomapFile(kGeb079);
    if (!r.ok()) throw std::runtime_error(r.error);
    return WorldSnapshot::Build(*r.map, {}, {}, nullptr);
  }();
  return world;
}

planner::Pose RandomPose(std::mt19937_64& rng, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  planner::Pose X = planner::Pose::Identity();
  X.linear() = q.toRotationMatrix();
  for (int a = 0; a < 3; ++a) X.translation()[a] = lo[a] + u(rng) * (hi[a] - lo[a]);
  return X;
}

// Akenine-Moeller's separating-axis test of a triangle and an axis-aligned box: the analytic
// reference, independent of FCL and of voxels.
bool TriangleMeetsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                      const planner::Box3& box) {
  const Eigen::Vector3d h = box.sizes() / 2;
  const Eigen::Vector3d v[3] = {a - box.center(), b - box.center(), c - box.center()};
  const Eigen::Vector3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const double r = h.dot(axis.cwiseAbs());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  for (const Eigen::Vector3d& edge : e) {
    for (int j = 0; j < 3; ++j) {
      if (separated(Eigen::Vector3d::Unit(j).cross(edge))) return false;
    }
  }
  for (int j = 0; j < 3; ++j) {
    if (separated(Eigen::Vector3d::Unit(j))) return false;
  }
  return !separated(e[0].cross(e[1]));
}

planner::Pose X_far() {
  planner::Pose X = planner::Pose::Identity();
  X.translation() = Eigen::Vector3d(500, 0, 0);
  return X;
}

bool ShapeMeetsBox(const planner::Shape& shape, const planner::Pose& X_WO,
                   const planner::Box3& box) {
  for (const Eigen::Vector3i& t : shape.triangles) {
    if (TriangleMeetsBox(X_WO * shape.vertices[t[0]], X_WO * shape.vertices[t[1]],
                         X_WO * shape.vertices[t[2]], box)) {
      return true;
    }
  }
  return false;
}

TEST(CollisionChecker, PlateHasAThousandTriangles) {
  EXPECT_EQ(CurvedPlate().triangles.size(), 1000u);
}

TEST(CollisionChecker, Geb079FreeSpaceIsFreeAndOccupiedVoxelsCollide) {
  const auto world = Geb079World();
  const octomap::OcTree& tree = world->map()->octree();
  const double res = world->resolution();
  WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  const planner::Shape plate = CurvedPlate();
  std::mt19937_64 rng(11);
  const planner::Box3& bounds = world->map_occupied_bounds();

  // Free: poses whose whole (voxel-grown) bounding box holds no occupied leaf, by OctoMap itself.
  int free_found = 0;
  for (int attempt = 0; attempt < 20000 && free_found < 50; ++attempt) {
    const planner::Pose X = RandomPose(rng, bounds.min(), bounds.max());
    planner::Box3 b(X * plate.bounds.min());
    for (int k = 0; k < 8; ++k)
      b.extend(X * plate.bounds.corner(static_cast<planner::Box3::CornerType>(k)));
    const Eigen::Vector3d lo = b.min().array() - res, hi = b.max().array() + res;
    bool occupied = false;
    for (auto it = tree.begin_leafs_bbx(octomap::point3d(lo.x(), lo.y(), lo.z()),
                                        octomap::point3d(hi.x(), hi.y(), hi.z()));
         it != tree.end_leafs_bbx() && !occupied; ++it) {
      occupied = tree.isNodeOccupied(*it);
    }
    if (occupied) continue;
    ++free_found;
    EXPECT_FALSE(checker.InCollision(1, plate, X)) << X.matrix();
  }
  EXPECT_EQ(free_found, 50);

  // Collision: the plate passes within 0.1 mm of O's origin; put the origin at an occupied voxel's
  // centre, at any rotation.
  std::vector<octomap::point3d> centres;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) centres.push_back(it.getCoordinate());
  }
  for (int i = 0; i < 50; ++i) {
    const octomap::point3d c = centres[rng() % centres.size()];
    planner::Pose X = RandomPose(rng, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    X.translation() = Eigen::Vector3d(c.x(), c.y(), c.z());
    EXPECT_TRUE(checker.InCollision(1, plate, X)) << X.matrix();
  }
  // Far outside the map: the bounding-box quick reject.
  planner::Pose far = planner::Pose::Identity();
  far.translation() = Eigen::Vector3d(500, 0, 0);
  EXPECT_FALSE(checker.InCollision(1, plate, far));
  EXPECT_EQ(checker.version(), 1u);
  EXPECT_DOUBLE_EQ(checker.resolution(), 0.08);
}

// The rasterised box against the analytic box at 1,000 random poses: never a false "free", and a
// false "collision" only where the shape comes within one voxel of the box.
TEST(CollisionChecker, RasterisedBoxAgreesWithAnalyticBox) {
  const double res = 0.02;
  const planner::Box3 box(Eigen::Vector3d(-0.193, -0.147, -0.089),
                          Eigen::Vector3d(0.207, 0.153, 0.111));
  Scene scene;
  BoxObstacle obstacle;
  obstacle.size = box.sizes();
  obstacle.X_WB.translation() = box.center();
  scene.boxes.push_back(obstacle);
  const auto world = WorldSnapshot::Build(RasteriseScene(scene, res), {}, {}, nullptr);
  WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  const planner::Shape plate = CurvedPlate(0.3, 0.15, 0.5, 14, 11);
  const planner::Box3 grown(box.min().array() - res, box.max().array() + res);
  std::mt19937_64 rng(5);
  int collisions = 0, frees = 0, near_surface = 0;
  for (int i = 0; i < 1000; ++i) {
    const planner::Pose X = RandomPose(rng, box.min().array() - 0.2, box.max().array() + 0.2);
    const bool analytic = ShapeMeetsBox(plate, X, box);
    const bool checked = checker.InCollision(7, plate, X);
    if (analytic) {
      EXPECT_TRUE(checked) << "false free at pose " << i << "\n" << X.matrix();
    }
    if (checked && !analytic) {
      ++near_surface;
      EXPECT_TRUE(ShapeMeetsBox(plate, X, grown)) << "false collision beyond one voxel, pose " << i;
    }
    (checked ? collisions : frees) += 1;
  }
  std::cout << collisions << " in collision, " << frees << " free, " << near_surface
            << " reported in collision within one voxel of the box\n";
  EXPECT_GT(collisions, 200);
  EXPECT_GT(frees, 200);
}

TEST(CollisionChecker, ChecksStaticBoxesAndMeshes) {
  Scene scene;
  BoxObstacle box;
  box.size = Eigen::Vector3d(0.2, 0.2, 2.0);
  box.X_WB = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ());
  box.X_WB.translation() = Eigen::Vector3d(2, 0, 0);
  scene.boxes.push_back(box);
  auto cube = std::make_shared<planner::Shape>();
  for (int i = 0; i < 8; ++i) cube->vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  cube->triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                     {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  cube->UpdateBounds();
  planner::Pose X_WM = planner::Pose::Identity();
  X_WM.translation() = Eigen::Vector3d(-3, 0, 0);
  scene.meshes.push_back({cube, X_WM});
  const auto world = WorldSnapshot::Build(std::nullopt, scene, {}, nullptr);
  WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  const planner::Shape plate = CurvedPlate();
  planner::Pose X = planner::Pose::Identity();
  X.translation() = Eigen::Vector3d(2, 0, 0.5);
  EXPECT_TRUE(checker.InCollision(1, plate, X));  // through the box
  X.translation() = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_FALSE(checker.InCollision(1, plate, X));  // between them
  X.translation() = Eigen::Vector3d(-2.5, 0.5, 0.5);
  EXPECT_FALSE(checker.InCollision(1, plate, X));  // inside the cube mesh, touching no face
  X.translation() = Eigen::Vector3d(-2.0, 0.5, 0.5);
  EXPECT_TRUE(checker.InCollision(1, plate, X));  // across the cube's x = 1 face
}

// The checker's voxel grid against FCL's octree traversal on the real map, at poses across the
// map and poses through occupied voxels: the same answer everywhere, and every witness an
// occupied voxel (by OctoMap) that the shape meets.
TEST(CollisionChecker, VoxelGridAgreesWithFclOctreeAndNamesAHitVoxel) {
  for (const auto& world : {Geb079World()}) {
    auto cache = std::make_shared<ShapeBvhCache>();
    const WorldCollisionChecker grid(world, cache, WorldCollisionChecker::Method::kVoxelGrid);
    const WorldCollisionChecker fcl(world, cache, WorldCollisionChecker::Method::kFclOctree);
    const octomap::OcTree& tree = world->map()->octree();
    const planner::Shape plate = CurvedPlate(0.3, 0.2, 0.6, 12, 9);
    std::vector<octomap::point3d> centres;
    for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
      if (tree.isNodeOccupied(*it)) centres.push_back(it.getCoordinate());
    }
    // Whether the leaf voxel at p is occupied in the snapshot (after dilation): its Morton code
    // in the snapshot's intervals.
    auto occupied = [&](const Eigen::Vector3d& p) {
      const octomap::OcTreeKey k = tree.coordToKey(p.x(), p.y(), p.z());
      std::uint64_t m = 0;
      for (int b = 0; b < 16; ++b) {
        for (int a = 0; a < 3; ++a) m |= std::uint64_t{(k[a] >> b) & 1u} << (3 * b + a);
      }
      for (const auto& [lo, hi] : world->occupied_voxels()) {
        if (m >= lo && m < hi) return true;
      }
      return false;
    };
    std::mt19937_64 rng(21);
    const planner::Box3& bounds = world->map_occupied_bounds();
    int collisions = 0, frees = 0;
    for (int i = 0; i < 3000; ++i) {
      planner::Pose X = RandomPose(rng, bounds.min(), bounds.max());
      if (i % 3 == 0) {  // near the surface of an obstacle: O's origin a little off a voxel
        const octomap::point3d c = centres[rng() % centres.size()];
        X.translation() = Eigen::Vector3d(c.x(), c.y(), c.z()) +
                          0.3 * Eigen::Vector3d::Random() * world->resolution();
      }
      planner::Box3 witness;
      const bool by_grid = grid.FindCollision(1, plate, X, &witness);
      ASSERT_EQ(by_grid, fcl.InCollision(1, plate, X)) << "pose " << i << "\n" << X.matrix();
      (by_grid ? collisions : frees) += 1;
      if (!by_grid) continue;
      ASSERT_FALSE(witness.isEmpty());
      EXPECT_NEAR(witness.sizes().maxCoeff(), world->resolution(), 1e-12);
      EXPECT_TRUE(occupied(witness.center()));
      EXPECT_TRUE(ShapeMeetsBox(plate, X, witness));
    }
    std::cout << collisions << " in collision, " << frees << " free\n";
    EXPECT_GT(collisions, 500);
    EXPECT_GT(frees, 500);
    EXPECT_EQ(grid.InCollision(1, plate, X_far()), false);
  }
}

// A shape's block bounds only let the checker skip runs of triangles that meet nothing: with and
// without them (the same plate, its blocks dropped), every answer and witness is the same, on the
// dilated map, under an exact margin and with unknown space an obstacle.
TEST(CollisionChecker, BlocksOfTrianglesSkipOnlyWhatMeetsNothing) {
  const planner::Shape plate = CurvedPlate(0.3, 0.2, 0.6, 12, 9);
  ASSERT_TRUE(plate.HasBlocks());
  planner::Shape unblocked = plate;
  unblocked.block_bounds.clear();
  ASSERT_FALSE(unblocked.HasBlocks());
  SnapshotOptions margin, unknown;
  margin.clearance_margin = 0.1;
  margin.clearance = 0.06;
  unknown.unknown_is_occupied = true;
  const octomap::OcTree& tree = Geb079World()->map()->octree();
  std::vector<octomap::point3d> centres;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) centres.push_back(it.getCoordinate());
  }
  for (const SnapshotOptions& options : {SnapshotOptions(), margin, unknown}) {
    const auto world = WorldSnapshot::Build(Geb079World()->map(), {}, options, nullptr);
    const WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
    std::mt19937_64 rng(17);
    const planner::Box3& bounds = world->map_occupied_bounds();
    int hits = 0, frees = 0;
    for (int i = 0; i < 2000; ++i) {
      planner::Pose X = RandomPose(rng, bounds.min(), bounds.max());
      if (i % 2 == 0) {  // near an obstacle, where blocks meet and miss bricks in turn
        const octomap::point3d c = centres[rng() % centres.size()];
        X.translation() = Eigen::Vector3d(c.x(), c.y(), c.z()) + 0.4 * Eigen::Vector3d::Random();
      }
      planner::Box3 with, without;
      const bool hit = checker.FindCollision(1, plate, X, &with);
      ASSERT_EQ(hit, checker.FindCollision(2, unblocked, X, &without)) << "pose " << i;
      ASSERT_TRUE(with.isApprox(without) || (with.isEmpty() && without.isEmpty())) << "pose " << i;
      (hit ? hits : frees) += 1;
    }
    std::cout << hits << " in collision, " << frees << " free\n";
    EXPECT_GT(hits, 200);
    EXPECT_GT(frees, 100);
  }
}

// Under a margin the grid checks the undilated voxels at the margin's distance: a shape collides
// exactly when its measured distance is at most the margin, the witness an occupied voxel of the
// map; and the snapshot's dilated voxels hold every point within the margin of an occupied voxel
// (dilating by whole voxels never under-approximates the distance, though it blocks more).
TEST(CollisionChecker, MarginCheckIsTheExactDistanceAndDilationIsNeverLess) {
  SnapshotOptions options;
  options.clearance_margin = 0.1;
  options.clearance = 0.06;
  const auto world = WorldSnapshot::Build(Geb079World()->map(), {}, options, nullptr);
  auto cache = std::make_shared<ShapeBvhCache>();
  const WorldCollisionChecker grid(world, cache, WorldCollisionChecker::Method::kVoxelGrid);
  EXPECT_DOUBLE_EQ(grid.clearance(), 0.06);
  EXPECT_DOUBLE_EQ(grid.motion_step(), 0.08);
  const octomap::OcTree& tree = world->map()->octree();
  const planner::Shape plate = CurvedPlate(0.3, 0.2, 0.6, 12, 9);
  std::vector<octomap::point3d> centres;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) centres.push_back(it.getCoordinate());
  }
  auto dilated = [&](const Eigen::Vector3d& p) {
    const octomap::OcTreeKey k = tree.coordToKey(p.x(), p.y(), p.z());
    std::uint64_t m = 0;
    for (int b = 0; b < 16; ++b) {
      for (int a = 0; a < 3; ++a) m |= std::uint64_t{(k[a] >> b) & 1u} << (3 * b + a);
    }
    for (const auto& [lo, hi] : world->occupied_voxels()) {
      if (m >= lo && m < hi) return true;
    }
    return false;
  };
  planner::Shape dot;  // a point, as a triangle of three equal vertices
  dot.vertices = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  dot.triangles = {{0, 1, 2}};
  dot.samples = dot.vertices;
  dot.UpdateBounds();
  std::mt19937_64 rng(5);
  int near = 0, clear = 0, points_near = 0, points_dilated_beyond = 0;
  for (int i = 0; i < 1500; ++i) {
    const octomap::point3d c = centres[rng() % centres.size()];
    planner::Pose X = RandomPose(rng, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    X.translation() = Eigen::Vector3d(c.x(), c.y(), c.z()) + 0.5 * Eigen::Vector3d::Random();
    planner::Box3 witness;
    const bool hit = grid.FindCollision(1, plate, X, &witness);
    planner::ObstacleProximity p;
    ASSERT_TRUE(grid.MeasureProximity(1, plate, X, 0.3, &p));
    ASSERT_EQ(hit, p.distance <= 0.1) << "pose " << i << ": distance " << p.distance;
    if (hit) {
      ASSERT_FALSE(witness.isEmpty());
      const octomap::OcTreeNode* node =
          tree.search(witness.center().x(), witness.center().y(), witness.center().z());
      ASSERT_TRUE(node != nullptr && tree.isNodeOccupied(node));
      EXPECT_EQ(p.kind, planner::ObstacleProximity::Kind::kOccupied);
    }
    (hit ? near : clear) += 1;
    // A point near the voxel: within the margin, its voxel is dilated.
    planner::Pose P = planner::Pose::Identity();
    P.translation() = Eigen::Vector3d(c.x(), c.y(), c.z()) + 0.15 * Eigen::Vector3d::Random();
    ASSERT_TRUE(grid.MeasureProximity(2, dot, P, 0.3, &p));
    if (p.distance <= 0.1) {
      ++points_near;
      EXPECT_TRUE(dilated(P.translation())) << "point " << i << ": the dilation misses it";
    } else if (dilated(P.translation())) {
      ++points_dilated_beyond;
    }
  }
  std::cout << near << " plates within the margin, " << clear << " beyond it; " << points_near
            << " points within it, " << points_dilated_beyond
            << " beyond it that the dilation blocks too\n";
  EXPECT_GT(near, 200);
  EXPECT_GT(clear, 200);
  EXPECT_GT(points_near, 200);
}

// The measured distance between a triangle and one occupied voxel (the cube [0, 0.1]^3), across
// a face, an edge and a corner, and 0 through it.
TEST(CollisionChecker, MeasuresTheExactDistanceToAVoxel) {
  auto tree = std::make_shared<octomap::OcTree>(0.1);
  tree->updateNode(octomap::point3d(0.05f, 0.05f, 0.05f), true);
  const auto world = WorldSnapshot::Build(OccupancyMap(tree, "OcTree"), {}, {}, nullptr);
  const WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  planner::Shape tri;
  tri.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}};
  tri.triangles = {{0, 1, 2}};
  tri.samples = tri.vertices;
  tri.UpdateBounds();
  auto distance = [&](const Eigen::Vector3d& at) {
    planner::Pose X = planner::Pose::Identity();
    X.translation() = at;
    planner::ObstacleProximity p;
    EXPECT_TRUE(checker.MeasureProximity(2, tri, X, 1.0, &p));
    return p.distance;
  };
  EXPECT_NEAR(distance({0.02, 0.02, 0.13}), 0.03, 1e-12);                      // above the top face
  EXPECT_NEAR(distance({-0.04, 0.05, -0.03}), std::hypot(0.03, 0.03), 1e-12);  // past an edge
  EXPECT_NEAR(distance({0.13, 0.13, 0.13}), std::sqrt(3 * 0.03 * 0.03), 1e-12);  // a corner
  EXPECT_EQ(distance({0.05, 0.05, 0.05}), 0.0);                                  // inside
  planner::Pose X = planner::Pose::Identity();
  X.translation() = Eigen::Vector3d(0.5, 0.5, 0.5);
  planner::ObstacleProximity p;
  ASSERT_TRUE(checker.MeasureProximity(2, tri, X, 0.1, &p));
  EXPECT_EQ(p.kind, planner::ObstacleProximity::Kind::kNone);  // nothing within 0.1 m
}

// The measured distance is the least over every occupied voxel, against a brute force over the
// map's leaves: a sparse random map whose rows of voxels straddle the grid's 64-bit words, and
// points all over and around it.
TEST(CollisionChecker, MeasuredDistanceIsTheLeastOverEveryOccupiedVoxel) {
  constexpr double kRes = 0.1;
  auto tree = std::make_shared<octomap::OcTree>(kRes);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> in_cube(0.0, 3.7);
  for (int i = 0; i < 300; ++i) {
    tree->updateNode(
        octomap::point3d(static_cast<float>(in_cube(rng)), static_cast<float>(in_cube(rng)),
                         static_cast<float>(in_cube(rng))),
        true);
  }
  const auto world = WorldSnapshot::Build(OccupancyMap(tree, "OcTree"), {}, {}, nullptr);
  const WorldCollisionChecker checker(world, std::make_shared<ShapeBvhCache>());
  std::vector<planner::Box3> voxels;
  for (auto it = tree->begin_leafs(); it != tree->end_leafs(); ++it) {
    if (!tree->isNodeOccupied(*it)) continue;
    const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
    const Eigen::Vector3d half = Eigen::Vector3d::Constant(it.getSize() / 2);
    voxels.emplace_back(c - half, c + half);
  }
  ASSERT_GT(voxels.size(), 250u);
  planner::Shape dot;
  dot.vertices = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  dot.triangles = {{0, 1, 2}};
  dot.samples = dot.vertices;
  dot.UpdateBounds();
  std::uniform_real_distribution<double> around(-0.5, 4.2);
  constexpr double kReach = 0.7;
  int measured = 0;
  for (int i = 0; i < 400; ++i) {
    planner::Pose X = planner::Pose::Identity();
    X.translation() = Eigen::Vector3d(around(rng), around(rng), around(rng));
    double least = kReach;
    for (const planner::Box3& v : voxels) {
      least = std::min(least, v.exteriorDistance(X.translation()));
    }
    planner::ObstacleProximity p;
    ASSERT_TRUE(checker.MeasureProximity(2, dot, X, kReach, &p));
    if (least < kReach) {
      ++measured;
      ASSERT_EQ(p.kind, planner::ObstacleProximity::Kind::kOccupied) << "point " << i;
      EXPECT_NEAR(p.distance, least, 1e-9) << "point " << i;
    } else {
      EXPECT_EQ(p.kind, planner::ObstacleProximity::Kind::kNone) << "point " << i;
    }
  }
  EXPECT_GT(measured, 200);
}

// Unknown space as obstacle: a map that knows a free box (and one occupied voxel in it) blocks a
// shape that reaches out of the box or beyond the map, names what it comes nearest as unknown,
// and, told unknown is free, lets both through.
TEST(CollisionChecker, UnknownSpaceIsAnObstacleWhenConfigured) {
  Scene scene;
  BoxObstacle pillar;
  pillar.size = Eigen::Vector3d(0.1, 0.1, 0.1);
  pillar.X_WB.translation() = Eigen::Vector3d(0.85, 0.5, 0.5);
  scene.boxes.push_back(pillar);
  const OccupancyMap map =
      RasteriseScene(scene, 0.1, planner::Box3(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()));
  planner::Shape tri;
  tri.vertices = {{0, 0, 0}, {0.2, 0, 0}, {0, 0.2, 0}};
  tri.triangles = {{0, 1, 2}};
  tri.samples = tri.vertices;
  tri.UpdateBounds();
  auto at = [](double x, double y, double z) {
    planner::Pose X = planner::Pose::Identity();
    X.translation() = Eigen::Vector3d(x, y, z);
    return X;
  };
  SnapshotOptions unknown;
  unknown.unknown_is_occupied = true;
  const auto blocked = WorldSnapshot::Build(map, {}, unknown, nullptr);
  const auto open = WorldSnapshot::Build(map, {}, {}, nullptr);
  auto cache = std::make_shared<ShapeBvhCache>();
  for (const auto method :
       {WorldCollisionChecker::Method::kVoxelGrid, WorldCollisionChecker::Method::kFclOctree}) {
    const WorldCollisionChecker u(blocked, cache, method), f(open, cache, method);
    EXPECT_FALSE(u.InCollision(3, tri, at(0.3, 0.3, 0.5)));  // inside the known box
    EXPECT_TRUE(u.InCollision(3, tri, at(1.0, 0.1, 0.5)));   // reaching out of it
    EXPECT_TRUE(u.InCollision(3, tri, at(5.0, 5.0, 5.0)));   // far beyond the map
    EXPECT_TRUE(u.InCollision(3, tri, at(0.7, 0.45, 0.5)));  // the pillar
    EXPECT_FALSE(f.InCollision(3, tri, at(1.0, 0.1, 0.5)));
    EXPECT_FALSE(f.InCollision(3, tri, at(5.0, 5.0, 5.0)));
  }
  const WorldCollisionChecker u(blocked, cache);
  planner::ObstacleProximity p;
  ASSERT_TRUE(u.MeasureProximity(3, tri, at(1.0, 0.1, 0.5), 0.5, &p));
  EXPECT_EQ(p.kind, planner::ObstacleProximity::Kind::kUnknown);
  EXPECT_EQ(p.distance, 0.0);
  // Nearer the pillar (under 0.16 m) than the unknown space beyond the box (0.35 m).
  ASSERT_TRUE(u.MeasureProximity(3, tri, at(0.45, 0.35, 0.5), 0.5, &p));
  EXPECT_EQ(p.kind, planner::ObstacleProximity::Kind::kOccupied);
  EXPECT_GT(p.distance, 0.0);
  EXPECT_LT(p.distance, 0.16);
}

// FilledPart after a map change (voxels filled and freed around occupied voxels, and a new box
// obstacle): what it finds in collision collides on the new map, with a witness the shape meets;
// and a pose free on the old map collides on the new map exactly when the part says so (what a
// roadmap's repair of its free items rests on).
TEST(CollisionChecker, FilledPartDecidesWhatWasFreeAsTheWholeNewMapDoes) {
  const auto world = Geb079World();
  auto cache = std::make_shared<ShapeBvhCache>();
  const octomap::OcTree& tree = world->map()->octree();
  std::vector<octomap::point3d> centres;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (tree.isNodeOccupied(*it)) centres.push_back(it.getCoordinate());
  }
  auto changed = std::make_shared<octomap::OcTree>(tree);
  std::mt19937_64 rng(8);
  const double res = world->resolution();
  std::vector<Eigen::Vector3d> around;
  for (int ball = 0; ball < 12; ++ball) {
    const octomap::point3d c = centres[rng() % centres.size()];
    around.emplace_back(c.x(), c.y(), c.z());
    for (int z = -3; z <= 3; ++z) {
      for (int y = -3; y <= 3; ++y) {
        for (int x = -3; x <= 3; ++x) {
          if (rng() % 3 != 0) continue;
          const octomap::OcTreeKey k =
              changed->coordToKey(c.x() + x * res, c.y() + y * res, c.z() + z * res);
          const octomap::OcTreeNode* v = changed->search(k);
          changed->setNodeValue(k, v && changed->isNodeOccupied(v)
                                       ? changed->getClampingThresMinLog()
                                       : changed->getClampingThresMaxLog());
        }
      }
    }
  }
  changed->updateInnerOccupancy();
  Scene scene;
  BoxObstacle box;
  box.size = Eigen::Vector3d(0.3, 0.2, 0.4);
  box.X_WB = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ());
  box.X_WB.translation() = around.front() + Eigen::Vector3d(0.5, 0, 0);
  scene.boxes.push_back(box);
  const auto world2 = WorldSnapshot::Build(OccupancyMap(changed, "OcTree"), scene, {}, world.get());
  const WorldCollisionChecker before(world, cache), after(world2, cache);
  const std::unique_ptr<planner::CollisionChecker> part =
      after.FilledPart(world2->changed_region());
  ASSERT_NE(part, nullptr);
  EXPECT_EQ(part->version(), world2->version());
  EXPECT_EQ(part->resolution(), res);
  const planner::Shape plate = CurvedPlate(0.12, 0.1, 0.6, 10, 8);
  int newly_blocked = 0, stayed_free = 0, part_hits = 0;
  for (int i = 0; i < 4000; ++i) {
    planner::Pose X = RandomPose(rng, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    X.translation() = around[rng() % around.size()] + 0.4 * Eigen::Vector3d::Random();
    planner::Box3 witness;
    const bool in_part = part->FindCollision(1, plate, X, &witness);
    const bool now = after.InCollision(1, plate, X);
    if (in_part) {
      ++part_hits;
      ASSERT_TRUE(now) << "pose " << i;
      ASSERT_FALSE(witness.isEmpty());
      EXPECT_TRUE(ShapeMeetsBox(plate, X, witness)) << "pose " << i;
    }
    if (before.InCollision(1, plate, X)) continue;
    ASSERT_EQ(in_part, now) << "pose " << i << " free before the change\n" << X.matrix();
    (now ? newly_blocked : stayed_free) += 1;
  }
  std::cout << part_hits << " poses in collision with the filled part, " << newly_blocked
            << " free poses blocked by the change, " << stayed_free << " still free\n";
  EXPECT_GT(newly_blocked, 50);
  EXPECT_GT(stayed_free, 50);
  // Nothing changed: an empty part, which finds nothing.
  const auto same = WorldSnapshot::Build(*world->map(), {}, {}, world.get());
  const WorldCollisionChecker unchanged(same, cache);
  const auto none = unchanged.FilledPart(same->changed_region());
  ASSERT_NE(none, nullptr);
  EXPECT_FALSE(none->InCollision(1, plate, planner::Pose::Identity()));
  // A region that does not lead to this world names no part.
  EXPECT_EQ(before.FilledPart(world2->changed_region()), nullptr);
}

TEST(CollisionChecker, ThreadsAgreeWithOneThread) {
  const auto world = Geb079World();
  auto cache = std::make_shared<ShapeBvhCache>();
  const WorldCollisionChecker checker(world, cache, WorldCollisionChecker::Method::kFclOctree);
  const planner::Shape plate = CurvedPlate();
  std::mt19937_64 rng(3);
  std::vector<planner::Pose, Eigen::aligned_allocator<planner::Pose>> poses;
  for (int i = 0; i < 300; ++i) {
    poses.push_back(
        RandomPose(rng, world->map_occupied_bounds().min(), world->map_occupied_bounds().max()));
  }
  std::vector<char> expected;
  for (const planner::Pose& X : poses) expected.push_back(checker.InCollision(1, plate, X));
  std::vector<std::thread> threads;
  std::atomic<int> mismatches{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      // Two keys per thread: threads build and share BVHs at the same time.
      for (std::size_t i = 0; i < poses.size(); ++i) {
        const std::uint64_t key = 100 + (i + t) % 2;
        if (checker.InCollision(key, plate, poses[i]) != static_cast<bool>(expected[i])) {
          ++mismatches;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(cache->size(), 3u);

  // The voxel grid from several threads: the same answers, and no BVH built for the map.
  auto grid_cache = std::make_shared<ShapeBvhCache>();
  const WorldCollisionChecker grid(world, grid_cache);
  threads.clear();
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (std::size_t i = 0; i < poses.size(); ++i) {
        if (grid.InCollision(1, plate, poses[i]) != static_cast<bool>(expected[i])) ++mismatches;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(mismatches.load(), 0);
  EXPECT_EQ(grid_cache->size(), 0u);
}

TEST(CollisionChecker, CacheStaysWithinItsByteBudget) {
  const planner::Shape plate = CurvedPlate();
  ShapeBvhCache probe;
  probe.Get(1, plate);
  const std::size_t one = probe.bytes();
  ASSERT_GT(one, 1000 * sizeof(Eigen::Vector3i));
  auto cache = std::make_shared<ShapeBvhCache>(one * 5 / 2);
  for (std::uint64_t key = 1; key <= 6; ++key) {
    cache->Get(key, plate);
    EXPECT_LE(cache->bytes(), cache->max_bytes());
  }
  EXPECT_EQ(cache->size(), 2u);  // the two used last
  EXPECT_EQ(cache->misses(), 6u);
  cache->Get(6, plate);
  EXPECT_EQ(cache->hits(), 1u);
  cache->Get(1, plate);  // evicted: built again
  EXPECT_EQ(cache->misses(), 7u);
  const WorldCollisionChecker checker(Geb079World(), cache);
  planner::Shape empty;
  try {
    checker.InCollision(9, empty, planner::Pose::Identity());
    FAIL() << "a shape without triangles must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "shape 9 has no triangles");
  }
}

TEST(CollisionChecker, ChecksAllocateNothingOnceTheShapeIsCached) {
  const WorldCollisionChecker checker(Geb079World(), std::make_shared<ShapeBvhCache>());
  const planner::Shape plate = CurvedPlate();
  std::mt19937_64 rng(9);
  std::vector<planner::Pose, Eigen::aligned_allocator<planner::Pose>> poses;
  for (int i = 0; i < 500; ++i) {
    poses.push_back(RandomPose(rng, Geb079World()->map_occupied_bounds().min(),
                               Geb079World()->map_occupied_bounds().max()));
  }
  int collisions = 0;
  for (const planner::Pose& X : poses) collisions += checker.InCollision(1, plate, X);
  ASSERT_GT(collisions, 0);
  ASSERT_LT(collisions, 500);
  const long before = testing::AllocationCount();
  for (const planner::Pose& X : poses) checker.InCollision(1, plate, X);
  EXPECT_EQ(testing::AllocationCount() - before, 0);
}

}  // namespace
}  // namespace deformd::perception
