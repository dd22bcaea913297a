# The build tree's library cache for the tests (DEFORMD_CACHE_DIR; deformd_add_test tells every
# test as DEFORMD_TEST_CACHE_DIR).
set(DEFORMD_TEST_CACHE_DIR ${CMAKE_BINARY_DIR}/test-cache)
add_subdirectory(support)
add_subdirectory(planner)
add_subdirectory(perception)
if(NOT DEFORMD_UNIT_ONLY)
  # The plate-u-hole library that the service and integration tests share, built once into the
  # build tree's cache by a ctest fixture that runs before them, so that tests running side by
  # side do not each build it.
  add_test(NAME plate_u_hole_library
    COMMAND deformctl plan-offline --scenario ${PROJECT_SOURCE_DIR}/deploy/scenarios/plate-u-hole.yaml)
  set_tests_properties(plate_u_hole_library PROPERTIES FIXTURES_SETUP plate_u_hole_library
    ENVIRONMENT "DEFORMD_CACHE_DIR=${DEFORMD_TEST_CACHE_DIR}" LABELS integration TIMEOUT 300)
  # The steel plate on the real scan geb079 solved and validated offline, which also puts its
  # library (the same file as plate-u-hole's when their library options agree) into the cache.
  add_test(NAME geb079_plate_library
    COMMAND deformctl plan-offline --scenario ${PROJECT_SOURCE_DIR}/deploy/scenarios/geb079-plate.yaml
      --validate)
  set_tests_properties(geb079_plate_library PROPERTIES FIXTURES_SETUP geb079_plate_library
    ENVIRONMENT "DEFORMD_CACHE_DIR=${DEFORMD_TEST_CACHE_DIR}" LABELS integration TIMEOUT 300)
  deformd_test_program(deformctl)
  add_subdirectory(service)
  add_subdirectory(integration)
endif()
