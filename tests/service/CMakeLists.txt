# service unit tests
deformd_add_test(NAME service_object_file_test SOURCES object_file_test.cc
                 LIBS deformd::service LABELS unit)
deformd_add_test(NAME service_scenario_test SOURCES scenario_test.cc
                 LIBS deformd::service LABELS integration TIMEOUT 900)
target_compile_definitions(service_scenario_test PRIVATE DEFORMCTL="$<TARGET_FILE:deformctl>")
add_dependencies(service_scenario_test deformctl)
deformd_add_test(NAME service_cli_library_test SOURCES cli_library_test.cc
                 LIBS deformd::service CLI11::CLI11 nlohmann_json::nlohmann_json LABELS unit)
