# deformd::perception: OctoMap decoding, world snapshots, FCL collision, change detection.
add_library(deformd_perception
  src/octomap_decoder.cc
  src/map_intake.cc
  src/scene.cc
  src/world_snapshot.cc
  src/obstacle_region.cc
  src/collision_checker.cc
  src/triangle_distance.cc
)
add_library(deformd::perception ALIAS deformd_perception)
target_include_directories(deformd_perception PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(deformd_perception
  PUBLIC deformd::planner
  PRIVATE fcl octomap)
deformd_library(deformd_perception)

# deformd::mesh_file: mesh obstacles read from STL, OBJ or PLY files through assimp, apart so that
# only what reads scenarios with meshes (deformctl, tests, benchmarks) links assimp; deformd not.
find_package(assimp REQUIRED)
add_library(deformd_mesh_file src/mesh_file.cc)
add_library(deformd::mesh_file ALIAS deformd_mesh_file)
target_link_libraries(deformd_mesh_file PUBLIC deformd::perception PRIVATE assimp::assimp)
deformd_library(deformd_mesh_file)
