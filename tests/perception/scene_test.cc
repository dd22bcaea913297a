#include "deformd/perception/scene.h"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <fstream>

#include "deformd/perception/mesh_file.h"
#include "deformd/perception/octomap_decoder.h"

namespace deformd::perception {
namespace {

// A unit cube [0, 1]^3 in three file formats.
const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
    "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\nf 3 7 4\nf 4 7 8\n"
    "f 1 5 3\nf 3 5 7\nf 2 4 6\nf 4 8 6\n";

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string CubeStl() {
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  std::string s = "solid cube\n";
  for (const auto& t : f) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int i : t) {
      s += "   vertex " + std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " +
           std::to_string((i >> 2) & 1) + "\n";
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid cube\n";
}

std::string CubePly() {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    s += std::to_string(i & 1) + " " + std::to_string((i >> 1) & 1) + " " +
         std::to_string((i >> 2) & 1) + "\n";
  }
  return s + "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
}

TEST(Scene, LoadsStlObjAndPlyMeshes) {
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"cube.obj", kCubeObj}, {"cube.stl", CubeStl()}, {"cube.ply", CubePly()}}) {
    SCOPED_TRACE(name);
    const planner::Shape mesh = LoadMesh(WriteFile(name, text), 0.5);
    EXPECT_EQ(mesh.triangles.size(), 12u);  // the PLY's quads triangulated
    EXPECT_TRUE(mesh.bounds.min().isApprox(Eigen::Vector3d::Zero()));
    EXPECT_TRUE(mesh.bounds.max().isApprox(Eigen::Vector3d::Constant(0.5)));
  }
}

TEST(Scene, RejectsUnreadableMeshes) {
  try {
    LoadMesh(WriteFile("junk.stl", "this is not a mesh"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read the mesh '"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadMesh("/nonexistent/mesh.stl"), std::runtime_error);
  EXPECT_THROW(LoadMesh(WriteFile("ok.obj", kCubeObj), -1.0), std::invalid_argument);
}

TEST(Scene, RasterisesBoxesAndMeshSurfaces) {
  Scene scene;
  BoxObstacle box;  // [0.01, 0.19] x [0.01, 0.09] x [0.01, 0.09]: 4 x 2 x 2 voxels of 0.05
  box.size = Eigen::Vector3d(0.18, 0.08, 0.08);
  box.X_WB.translation() = Eigen::Vector3d(0.1, 0.05, 0.05);
  scene.boxes.push_back(box);
  const OccupancyMap boxes = RasteriseScene(scene, 0.05);
  // Told what it saw, the rasteriser marks the rest of that box free, as a sensor would.
  {
    const planner::Box3 seen(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
    const OccupancyMap known = RasteriseScene(scene, 0.05, seen);
    const MapStats with = ComputeMapStats(known), without = ComputeMapStats(boxes);
    EXPECT_EQ(with.num_occupied_leaves > 0, true);
    EXPECT_NEAR(with.occupied_volume, without.occupied_volume, 1e-9);
    EXPECT_EQ(without.num_free_leaves, 0u);
    EXPECT_GT(with.num_free_leaves, 0u);
    const octomap::OcTreeNode* far = known.octree().search(0.9, -0.9, 0.9);
    ASSERT_NE(far, nullptr);
    EXPECT_FALSE(known.octree().isNodeOccupied(far));
    EXPECT_EQ(known.octree().search(1.5, 1.5, 1.5), nullptr);  // beyond: unknown
  }
  MapStats stats = ComputeMapStats(boxes);
  EXPECT_NEAR(stats.occupied_volume, 16 * 0.05 * 0.05 * 0.05, 1e-12);
  EXPECT_LT(stats.occupied_bounds.min().norm(), 1e-6);  // OctoMap keeps coordinates as float
  EXPECT_LT((stats.occupied_bounds.max() - Eigen::Vector3d(0.2, 0.1, 0.1)).norm(), 1e-6);

  // A cube mesh of 0.96 m at 0.1 m voxels: its surface, not its inside.
  Scene mesh_scene;
  auto cube = std::make_shared<planner::Shape>(LoadMesh(WriteFile("cube.obj", kCubeObj), 0.96));
  planner::Pose X_WM = planner::Pose::Identity();
  X_WM.translation() = Eigen::Vector3d::Constant(0.02);
  mesh_scene.meshes.push_back({cube, X_WM});
  const OccupancyMap shell = RasteriseScene(mesh_scene, 0.1);
  const octomap::OcTree& tree = shell.octree();
  stats = ComputeMapStats(shell);
  EXPECT_NEAR(stats.occupied_volume, (1000 - 8 * 8 * 8) * 1e-3, 1e-9);  // a 10^3 shell
  const octomap::OcTreeNode* inside = tree.search(0.5, 0.5, 0.5);
  EXPECT_TRUE(inside == nullptr || !tree.isNodeOccupied(inside));

  // Written as .bt, read back the same.
  const std::string path = ::testing::TempDir() + "/shell.bt";
  WriteOctomapBtFile(shell, path);
  const DecodeResult back = ReadOctomapFile(path);
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_EQ(ComputeMapStats(*back.map).num_occupied_leaves, stats.num_occupied_leaves);
  EXPECT_EQ(EncodeOctomapBinary(*back.map), EncodeOctomapBinary(shell));
}

TEST(Scene, RejectsBadScenes) {
  Scene scene;
  BoxObstacle box;
  box.size = Eigen::Vector3d(-1, 1, 1);
  scene.boxes.push_back(box);
  EXPECT_THROW(RasteriseScene(scene, 0.1), std::invalid_argument);
  scene.boxes[0].size = Eigen::Vector3d(100, 100, 100);
  try {
    RasteriseScene(scene, 0.01);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("more than the limit of 50000000"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(RasteriseScene({}, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace deformd::perception
