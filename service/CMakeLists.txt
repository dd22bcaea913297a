# deformd::service: DDS endpoints, threads, config, the deformd daemon and the deformctl command line.
# cairo draws deformctl render's PNGs (libcairo2-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(Cairo REQUIRED IMPORTED_TARGET GLOBAL cairo)

add_library(deformd_service
  src/cli_map_info.cc
  src/cli_plan_offline.cc
  src/cli_library_info.cc
  src/cli_precompute.cc
  src/cli_plan.cc
  src/cli_publish_map.cc
  src/cli_solve.cc
  src/client.cc
  src/cli_status.cc
  src/cli_version.cc
  src/cli_render.cc
  src/cli_watch.cc
  src/library_report.cc
  src/log.cc
  src/message_text.cc
  src/object_file.cc
  src/scenario_file.cc
  src/scenario_run.cc
  src/config.cc
  src/dds_entities.cc
  src/dds_options.cc
  src/dds_profiles.cc
  src/plan_request.cc
  src/plan_service.cc
  src/plan_validation.cc
  src/request_layout.cc
  src/ros_graph.cc
  src/security.cc
  src/planners.cc
  src/serve.cc
  src/path_render.cc
  src/trajectory_capture.cc
  src/trajectory_stream.cc
  src/trajectory_streamer.cc
  src/actuator_trajectory.cc
  src/yaml_fields.cc
)
add_library(deformd::service ALIAS deformd_service)
target_include_directories(deformd_service PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(deformd_service PUBLIC DEFORMD_VERSION="${PROJECT_VERSION}")
target_link_libraries(deformd_service
  PUBLIC deformd::idl deformd::perception deformd::planner fastrtps fastcdr
  PRIVATE CLI11::CLI11 yaml-cpp nlohmann_json::nlohmann_json PkgConfig::Cairo spdlog::spdlog)
deformd_library(deformd_service)
# CLI11 is header-only: each file that builds a CLI::App compiles the same inline code again
# (~20 s of -O3 each on a free core). The files that use it compile as two unity files, one per
# core of a CI machine, instead of twelve.
set_target_properties(deformd_service PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(src/cli_watch.cc src/cli_render.cc src/cli_plan.cc src/cli_solve.cc
  src/cli_library_info.cc src/dds_options.cc PROPERTIES UNITY_GROUP cli_a)
set_source_files_properties(src/cli_publish_map.cc src/cli_plan_offline.cc src/cli_status.cc
  src/cli_map_info.cc src/cli_version.cc src/cli_precompute.cc PROPERTIES UNITY_GROUP cli_b)

add_executable(deformctl tools/deformctl_main.cc)
target_link_libraries(deformctl PRIVATE deformd::service CLI11::CLI11)
deformd_target_defaults(deformctl)

add_executable(deformd tools/deformd_main.cc)
target_link_libraries(deformd PRIVATE deformd::service CLI11::CLI11)
deformd_target_defaults(deformd)
