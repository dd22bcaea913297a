# deformd::service: DDS endpoints, threads, config, the deformd daemon and the deformctl command line.
add_library(deformd_service
  src/cli_map_info.cc
  src/cli_plan_offline.cc
  src/cli_library_info.cc
  src/cli_precompute.cc
  src/cli_plan.cc
  src/cli_solve.cc
  src/client.cc
  src/cli_status.cc
  src/cli_version.cc
  src/library_report.cc
  src/object_file.cc
  src/scenario_file.cc
  src/scenario_run.cc
  src/config.cc
  src/dds_entities.cc
  src/dds_options.cc
  src/dds_profiles.cc
  src/plan_request.cc
  src/plan_service.cc
  src/serve.cc
  src/yaml_fields.cc
)
add_library(deformd::service ALIAS deformd_service)
target_include_directories(deformd_service PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(deformd_service PUBLIC DEFORMD_VERSION="${PROJECT_VERSION}")
target_link_libraries(deformd_service
  PUBLIC deformd::idl deformd::perception deformd::planner fastrtps fastcdr
  PRIVATE CLI11::CLI11 yaml-cpp nlohmann_json::nlohmann_json)
deformd_library(deformd_service)

add_executable(deformctl tools/deformctl_main.cc)
target_link_libraries(deformctl PRIVATE deformd::service CLI11::CLI11)
deformd_target_defaults(deformctl)

add_executable(deformd tools/deformd_main.cc)
target_link_libraries(deformd PRIVATE deformd::service CLI11::CLI11)
deformd_target_defaults(deformd)
