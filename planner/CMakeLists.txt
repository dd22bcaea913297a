# deformd::planner: mechanics, deformation library, roadmap, search, trajectories.
# Links Eigen alone: a DDS, FCL or OctoMap include here fails to build, by design.
add_library(deformd_planner
  src/check.cc
  src/file_framing.cc
  src/geometry.cc
  src/roadmap/cell_index.cc
  src/roadmap/deformation_set.cc
  src/roadmap/lifelong_search.cc
  src/roadmap/placement.cc
  src/roadmap/planned_path.cc
  src/roadmap/roadmap_eviction.cc
  src/roadmap/roadmap_file.cc
  src/roadmap/local_planner.cc
  src/roadmap/roadmap_graph.cc
  src/roadmap/roadmap_planner.cc
  src/roadmap/roadmap_repair.cc
  src/roadmap/workspace_roadmap.cc
  src/validation/path_validator.cc
  src/library/branch_guess.cc
  src/library/checksum.cc
  src/library/constraint_sequence.cc
  src/library/deformation_index.cc
  src/library/deformation_library.cc
  src/library/library_file.cc
  src/library/library_format.cc
  src/library/parallel_for.cc
  src/mechanics/banded_cholesky.cc
  src/mechanics/bent_curve.cc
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
