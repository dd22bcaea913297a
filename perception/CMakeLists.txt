# deformd::perception: OctoMap decoding, world snapshots, FCL collision, change detection.
add_library(deformd_perception INTERFACE)
add_library(deformd::perception ALIAS deformd_perception)
target_include_directories(deformd_perception INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(deformd_perception INTERFACE deformd::planner)
