# service tests. DDS tests take their domain id from tests/support/domain_ids.h; those with
# PROFILES run once per Fast DDS profile of deploy/fastdds/.

deformd_add_test(NAME service_bounded_queue_test SOURCES bounded_queue_test.cc
  LIBS deformd::dds LABELS unit)

deformd_add_test(NAME service_ros2_wire_test SOURCES ros2_wire_test.cc
  LIBS deformd::idl LABELS unit)
deformd_add_test(NAME service_ros2_interfaces_test SOURCES ros2_interfaces_test.cc LABELS unit)
# request_layout_test: plan requests decoded in both layouts, the previous one's read as BEST.
deformd_add_test(NAME service_request_layout_test SOURCES request_layout_test.cc
  LIBS deformd::dds LABELS unit)

deformd_add_test(NAME service_dds_profiles_test SOURCES dds_profiles_test.cc
  LIBS deformd::dds LABELS unit)
set_tests_properties(service_dds_profiles_test PROPERTIES
  ENVIRONMENT_MODIFICATION "FASTRTPS_DEFAULT_PROFILES_FILE=unset:")

deformd_add_test(NAME service_dds_entities_test SOURCES dds_entities_test.cc
  LIBS deformd::dds LABELS integration PROFILES udp_loopback shm)

deformd_add_test(NAME service_loopback_sockets_test SOURCES loopback_sockets_test.cc
  LIBS deformd::dds LABELS integration PROFILES udp_loopback shm)

deformd_add_test(NAME service_object_file_test SOURCES object_file_test.cc
                 LIBS deformd::files LABELS unit)
# One ctest entry per test, so the four scenarios run side by side (pipe-base alone is ~15 CPU-s).
deformd_add_test(NAME service_scenario_test SOURCES scenario_test.cc
                 LIBS deformd::scenario deformd::files deformd::perception deformd::planner LABELS integration TIMEOUT 900 EACH_TEST PROGRAMS deformctl)
# workspace_roadmap_test: ship-box's workspace roadmap on a map that does not know part of it.
deformd_add_test(NAME service_workspace_roadmap_test SOURCES workspace_roadmap_test.cc
                 LIBS deformd::scenario deformd::files deformd::perception deformd::planner LABELS integration TIMEOUT 600)
deformd_add_test(NAME service_cli_library_test SOURCES cli_library_test.cc
                 LIBS deformd::cli deformd::planner CLI11::CLI11 nlohmann_json::nlohmann_json LABELS unit)
deformd_add_test(NAME service_cli_solve_test SOURCES cli_solve_test.cc
                 LIBS deformd::cli CLI11::CLI11 nlohmann_json::nlohmann_json LABELS unit)

deformd_add_test(NAME service_config_test SOURCES config_test.cc
  LIBS deformd::daemon LABELS unit)
deformd_add_test(NAME service_ros2_config_test SOURCES ros2_config_test.cc
  LIBS deformd::daemon LABELS unit)
deformd_add_test(NAME service_plan_request_test SOURCES plan_request_test.cc
  LIBS deformd::daemon LABELS unit)
deformd_add_test(NAME service_plan_service_test SOURCES plan_service_test.cc
  LIBS deformd::daemon deformd::client deformd::dds LABELS integration PROFILES udp_loopback shm)

deformd_add_test(NAME service_trajectory_stream_test SOURCES trajectory_stream_test.cc
  LIBS deformd::daemon deformd_allocation_counter LABELS unit)
deformd_add_test(NAME service_trajectory_streamer_test SOURCES trajectory_streamer_test.cc
  LIBS deformd::daemon deformd::client deformd::dds LABELS integration PROFILES udp_loopback shm)
deformd_add_test(NAME service_trajectory_capture_test SOURCES trajectory_capture_test.cc
  LIBS deformd::cli LABELS unit)
deformd_add_test(NAME service_path_render_test SOURCES path_render_test.cc
  LIBS deformd::cli deformd::files deformd::planner PkgConfig::Cairo LABELS unit)

# Planners: the plate-u-hole library of the build tree's cache (tests/CMakeLists.txt).
deformd_add_test(NAME service_plan_validation_test SOURCES plan_validation_test.cc
  LIBS deformd::daemon deformd::scenario deformd::files deformd::perception deformd::planner LABELS unit FIXTURES plate_u_hole_library)
deformd_add_test(NAME service_planners_test SOURCES planners_test.cc
  LIBS deformd::daemon deformd::scenario deformd::files deformd::perception LABELS unit FIXTURES plate_u_hole_library)

# Hostile maps through Planners::UpdateMap after a roadmap is grown in the plate-u-hole map.
deformd_add_test(NAME service_hostile_map_test SOURCES hostile_map_test.cc
  LIBS deformd::daemon deformd::scenario deformd::files deformd::perception LABELS unit FIXTURES plate_u_hole_library)

# SIGKILL at 50 points of a roadmap save, 25 of a map update and 25 of a library build, each
# followed by a restart (`ctest -L crash`).
deformd_add_test(NAME service_crash_safety_test SOURCES crash_safety_test.cc
  LIBS deformd::daemon deformd::scenario deformd::files deformd::perception deformd::planner LABELS crash FIXTURES plate_u_hole_library TIMEOUT 600)

# SIGTERM during a library build ends deformd at once with nothing kept.
if(TARGET deformd)
  deformd_test_program(deformd)
  # The daemon links no drawing code and no mesh reader: deformctl render's cairo is the CLI's
  # alone, assimp is deformctl's for scenarios with mesh obstacles. deformctl must show both, so
  # that an ldd that prints nothing cannot pass.
  add_test(NAME service_deformd_links_no_cairo_no_assimp
    COMMAND sh -c "ldd \"$0\" | grep -E 'cairo|assimp' && exit 1; ldd \"$1\" > \"$2\" && grep -q cairo \"$2\" && grep -q assimp \"$2\""
      $<TARGET_FILE:deformd> $<TARGET_FILE:deformctl>
      ${CMAKE_CURRENT_BINARY_DIR}/deformctl_ldd.txt)
  set_tests_properties(service_deformd_links_no_cairo_no_assimp PROPERTIES LABELS unit
    TIMEOUT 30)
  add_test(NAME service_stop_while_loading
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/stop_while_loading.sh $<TARGET_FILE:deformd>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/stop_while_loading)
  set_tests_properties(service_stop_while_loading PROPERTIES LABELS unit TIMEOUT 120)
endif()

# DDS Security settings from a keystore deploy/keystore.sh makes at test time.
deformd_add_test(NAME service_security_test SOURCES security_test.cc
  LIBS deformd::daemon deformd::dds LABELS unit)
