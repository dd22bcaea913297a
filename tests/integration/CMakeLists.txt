# integration tests: separate processes over DDS, each on its own domain id (domain_ids.h), run
# once per Fast DDS profile in deploy/fastdds/ (deformd_add_test PROFILES).
add_executable(octomap_publisher octomap_publisher_main.cc)
target_link_libraries(octomap_publisher PRIVATE deformd::dds deformd::harness)
deformd_target_defaults(octomap_publisher)

deformd_add_test(NAME integration_octomap_roundtrip SOURCES octomap_roundtrip_test.cc
  LIBS deformd::dds LABELS integration PROFILES udp_loopback shm
  PROGRAMS octomap_publisher)

deformd_add_test(NAME integration_serve_status SOURCES serve_status_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::dds LABELS integration PROFILES udp_loopback shm
  PROGRAMS deformd deformctl)

# The service tests share the plate-u-hole library of the build tree's cache (the fixture of
# tests/CMakeLists.txt builds it first).
deformd_add_test(NAME integration_deformd_plan SOURCES deformd_plan_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon LABELS integration PROFILES udp_loopback shm
  FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

add_executable(plan_client plan_client_main.cc)
target_link_libraries(plan_client PRIVATE deformd::dds deformd::harness)
deformd_target_defaults(plan_client)

# Each test its own ctest entry (and DDS domain), so that ctest -j runs them side by side.
deformd_add_test(NAME integration_deformd_service SOURCES deformd_service_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon LABELS integration PROFILES udp_loopback
  EACH_TEST FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl plan_client)

# deformd serve with a workspace roadmap grown by deformctl precompute --scenario.
deformd_add_test(NAME integration_workspace_roadmap SOURCES workspace_roadmap_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon LABELS integration PROFILES udp_loopback shm
  FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

# The steel plate on the real scan geb079 over DDS, with the library its fixture
# (tests/CMakeLists.txt) put into the build tree's cache.
deformd_add_test(NAME integration_geb079_plate SOURCES geb079_plate_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::perception LABELS integration PROFILES udp_loopback shm
  FIXTURES geb079_plate_library
  PROGRAMS deformd deformctl)

# Streaming: a streamer driven without the planner (stream_driver), watched from other processes.
add_executable(stream_driver stream_driver_main.cc)
target_link_libraries(stream_driver PRIVATE deformd::daemon deformd::dds deformd::harness)
deformd_target_defaults(stream_driver)

deformd_add_test(NAME integration_stream_replace SOURCES stream_replace_test.cc
  LIBS deformd::cli deformd::client deformd::dds nlohmann_json::nlohmann_json LABELS integration PROFILES udp_loopback shm
  EACH_TEST
  PROGRAMS stream_driver deformctl)

# Another vendor: a Cyclone DDS peer (Debian's cyclonedds-dev, C API, hand-written descriptors: no
# idlc) against deformd, Cyclone on UDP loopback; deformd on UDP, or on shared memory for Fast DDS
# peers and UDP for the rest.
find_package(CycloneDDS CONFIG REQUIRED)
add_executable(cyclone_peer cyclone_peer_main.cc)
target_link_libraries(cyclone_peer PRIVATE CycloneDDS::ddsc)
deformd_target_defaults(cyclone_peer)
deformd_test_program(cyclone_peer)

deformd_add_test(NAME integration_cyclone_peer SOURCES cyclone_peer_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::dds LABELS integration
  PROFILES udp_loopback shm_udp_loopback EACH_TEST FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl cyclone_peer)

deformd_add_test(NAME integration_map_durability SOURCES map_durability_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::dds LABELS integration
  PROFILES udp_loopback shm FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

deformd_add_test(NAME integration_actuator_trajectory SOURCES actuator_trajectory_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::dds deformd::planner LABELS integration
  PROFILES udp_loopback shm FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

deformd_add_test(NAME integration_ros_graph SOURCES ros_graph_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::dds LABELS integration
  PROFILES udp_loopback shm FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

# DDS Security: deformd and its clients with a keystore deploy/keystore.sh makes at test time.
deformd_add_test(NAME integration_security SOURCES security_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::dds LABELS integration PROFILES udp_loopback
  EACH_TEST FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)

# A second instance, a primary and its standby, liveliness and the stop: processes are killed
# outright (SIGKILL), so over UDP only (a killed process can leave a shared-memory port locked).
deformd_add_test(NAME integration_high_availability SOURCES high_availability_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::client deformd::scenario deformd::daemon deformd::perception LABELS integration PROFILES udp_loopback
  EACH_TEST FIXTURES plate_u_hole_library
  PROGRAMS deformd deformctl)
