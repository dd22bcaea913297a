# deformd::planner: mechanics, deformation library, roadmap, search, trajectories.
# Links Eigen alone: a DDS, FCL or OctoMap include here fails to build, by design.
add_library(deformd_planner
  src/geometry.cc
  src/mechanics/bezier_plate.cc
  src/mechanics/elastic_rod.cc
  src/mechanics/equilibrium_solver.cc
  src/mechanics/object_spec.cc
  src/mechanics/plate_profile.cc
  src/mechanics/spline_plate.cc
  src/mechanics/spring_pipe.cc
)
add_library(deformd::planner ALIAS deformd_planner)
target_include_directories(deformd_planner PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(deformd_planner PUBLIC Eigen3::Eigen)
find_package(Threads REQUIRED)
target_link_libraries(deformd_planner PUBLIC Threads::Threads)
deformd_library(deformd_planner)
