# integration tests: separate processes over DDS, each on its own domain id (domain_ids.h), run
# once per Fast DDS profile in deploy/fastdds/ (deformd_add_test PROFILES).
add_executable(octomap_publisher octomap_publisher_main.cc)
target_link_libraries(octomap_publisher PRIVATE deformd::service)
deformd_target_defaults(octomap_publisher)

deformd_add_test(NAME integration_octomap_roundtrip SOURCES octomap_roundtrip_test.cc
  LIBS deformd::service LABELS integration PROFILES udp_loopback shm)
target_compile_definitions(integration_octomap_roundtrip PRIVATE
  DEFORMD_OCTOMAP_PUBLISHER="$<TARGET_FILE:octomap_publisher>")
add_dependencies(integration_octomap_roundtrip octomap_publisher)

deformd_add_test(NAME integration_serve_status SOURCES serve_status_test.cc
  LIBS nlohmann_json::nlohmann_json deformd::service LABELS integration PROFILES udp_loopback shm)
target_compile_definitions(integration_serve_status PRIVATE
  DEFORMD_BIN="$<TARGET_FILE:deformd>" DEFORMCTL_BIN="$<TARGET_FILE:deformctl>")
add_dependencies(integration_serve_status deformd deformctl)

deformd_add_test(NAME integration_deformd_plan SOURCES deformd_plan_test.cc
  LIBS deformd::service LABELS integration PROFILES udp_loopback shm)
target_compile_definitions(integration_deformd_plan PRIVATE
  DEFORMD_BIN="$<TARGET_FILE:deformd>" DEFORMCTL_BIN="$<TARGET_FILE:deformctl>")
add_dependencies(integration_deformd_plan deformd deformctl)

# Streaming: a streamer driven without the planner (stream_driver), watched from other processes.
add_executable(stream_driver stream_driver_main.cc)
target_link_libraries(stream_driver PRIVATE deformd::service)
deformd_target_defaults(stream_driver)

deformd_add_test(NAME integration_stream_replace SOURCES stream_replace_test.cc
  LIBS deformd::service nlohmann_json::nlohmann_json LABELS integration PROFILES udp_loopback shm)
target_compile_definitions(integration_stream_replace PRIVATE
  DEFORMD_STREAM_DRIVER="$<TARGET_FILE:stream_driver>" DEFORMCTL_BIN="$<TARGET_FILE:deformctl>")
add_dependencies(integration_stream_replace stream_driver deformctl)
