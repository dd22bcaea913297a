# deformd::perception: OctoMap decoding, world snapshots, FCL collision, change detection.
find_package(assimp REQUIRED)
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
  PRIVATE fcl octomap assimp::assimp)
deformd_library(deformd_perception)
