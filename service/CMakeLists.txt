# service/: everything above the planner, one library a dependency, so that each program links
# only what it uses (DESIGN.md §2). Every header is in include/deformd/service/; the generated
# IDL types are seen only here.
#   deformd_dds     DDS entities, profiles, topics and their QoS, security, the ROS graph, wire
#                   messages in words (Fast DDS and the IDL types)
#   deformd_files   object and scenario files and what a scenario makes: its library, map, world
#                   and query (yaml-cpp; planner, perception)
#   deformd_scenario  scenario files with their mesh obstacles read (files, mesh_file: assimp)
#   deformd_daemon  config, plan requests, planners, the plan service, map intake, the streamer
#                   and the Daemon that serves them (spdlog; dds, files)
#   deformd_client  the client library (dds)
#   deformd_cli     deformctl's verbs, trajectory capture, render (CLI11, nlohmann_json, cairo)
# deformd links the daemon alone: no drawing, no CLI verbs, no mesh files.

add_library(deformd_dds
  src/dds_entities.cc
  src/dds_options.cc
  src/dds_profiles.cc
  src/message_text.cc
  src/request_layout.cc
  src/ros_graph.cc
  src/security.cc
)
add_library(deformd::dds ALIAS deformd_dds)
target_include_directories(deformd_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(deformd_dds PUBLIC DEFORMD_VERSION="${PROJECT_VERSION}")
# CLI11 (header-only) for dds_options' --domain, --profile, --keystore and --enclave.
target_link_libraries(deformd_dds PUBLIC deformd::idl fastrtps fastcdr PRIVATE CLI11::CLI11)
deformd_library(deformd_dds)

add_library(deformd_files
  src/object_file.cc
  src/scenario_file.cc
  src/scenario_run.cc
  src/yaml_fields.cc
)
add_library(deformd::files ALIAS deformd_files)
target_include_directories(deformd_files PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(deformd_files PUBLIC deformd::perception deformd::planner
  PRIVATE yaml-cpp)
deformd_library(deformd_files)

add_library(deformd_scenario src/scenario_meshes.cc)
add_library(deformd::scenario ALIAS deformd_scenario)
target_link_libraries(deformd_scenario PUBLIC deformd::files PRIVATE deformd::mesh_file)
deformd_library(deformd_scenario)

add_library(deformd_daemon
  src/actuator_trajectory.cc
  src/config.cc
  src/log.cc
  src/plan_request.cc
  src/plan_service.cc
  src/plan_validation.cc
  src/planners.cc
  src/serve.cc
  src/trajectory_stream.cc
  src/trajectory_streamer.cc
)
add_library(deformd::daemon ALIAS deformd_daemon)
target_link_libraries(deformd_daemon
  PUBLIC deformd::dds deformd::files deformd::perception deformd::planner
  PRIVATE yaml-cpp spdlog::spdlog)
deformd_library(deformd_daemon)

add_library(deformd_client src/client.cc)
add_library(deformd::client ALIAS deformd_client)
target_link_libraries(deformd_client PUBLIC deformd::dds)
deformd_library(deformd_client)

# cairo draws deformctl render's PNGs (libcairo2-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(Cairo REQUIRED IMPORTED_TARGET GLOBAL cairo)
add_library(deformd_cli
  src/cli_library_info.cc
  src/cli_map_info.cc
  src/cli_plan.cc
  src/cli_plan_offline.cc
  src/cli_precompute.cc
  src/cli_publish_map.cc
  src/cli_render.cc
  src/cli_solve.cc
  src/cli_status.cc
  src/cli_version.cc
  src/cli_watch.cc
  src/library_report.cc
  src/path_render.cc
  src/trajectory_capture.cc
)
add_library(deformd::cli ALIAS deformd_cli)
target_link_libraries(deformd_cli
  PUBLIC deformd::client deformd::files deformd::scenario deformd::dds deformd::perception
    deformd::planner
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::Cairo)
deformd_library(deformd_cli)
# CLI11 is header-only: each file that builds a CLI::App compiles the same inline code again
# (~20 s of -O3 each on a free core). The files that use it compile as two unity files, one per
# core of a CI machine, instead of eleven.
set_target_properties(deformd_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(src/cli_watch.cc src/cli_render.cc src/cli_plan.cc src/cli_solve.cc
  src/cli_library_info.cc PROPERTIES UNITY_GROUP cli_a)
set_source_files_properties(src/cli_publish_map.cc src/cli_plan_offline.cc src/cli_status.cc
  src/cli_map_info.cc src/cli_version.cc src/cli_precompute.cc PROPERTIES UNITY_GROUP cli_b)

# What the tests and benchmarks link: every library above.
add_library(deformd_service INTERFACE)
add_library(deformd::service ALIAS deformd_service)
target_link_libraries(deformd_service INTERFACE deformd::dds deformd::files deformd::scenario
  deformd::daemon deformd::client deformd::cli)

add_executable(deformctl tools/deformctl_main.cc)
target_link_libraries(deformctl PRIVATE deformd::cli CLI11::CLI11)
deformd_target_defaults(deformctl)

add_executable(deformd tools/deformd_main.cc)
target_link_libraries(deformd PRIVATE deformd::daemon CLI11::CLI11)
deformd_target_defaults(deformd)
