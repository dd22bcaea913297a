# deformd: real-time planning of quasi-static paths for elastic objects (see ../shared/DESIGN.md).
cmake_minimum_required(VERSION 3.22)
project(deformd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DEFORMD_SANITIZE "Build our code with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEFORMD_UNIT_ONLY "Build only planner/ and perception/ with their unit tests (no DDS)" OFF)
option(DEFORMD_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(DEFORMD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; with DEFORMD_SANITIZE)" OFF)
# Added to every DDS domain id of the tests and benchmarks (tests/support/domain_ids.h), so two
# checkouts can run their tests on one machine at the same time without seeing each other.
set(DEFORMD_TEST_DOMAIN_OFFSET 0 CACHE STRING
    "Added to the DDS domain ids of tests and benchmarks (0-140)")
if(NOT DEFORMD_TEST_DOMAIN_OFFSET MATCHES "^[0-9]+$" OR DEFORMD_TEST_DOMAIN_OFFSET GREATER 140)
  message(FATAL_ERROR "DEFORMD_TEST_DOMAIN_OFFSET must be a whole number from 0 to 140 (domain "
                      "ids stay below 233, the largest UDP ports allow), got '${DEFORMD_TEST_DOMAIN_OFFSET}'")
endif()

find_program(DEFORMD_CCACHE ccache)
if(DEFORMD_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${DEFORMD_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(DeformdTargets)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
if(NOT DEFORMD_UNIT_ONLY)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(spdlog REQUIRED)
endif()
find_package(fcl REQUIRED)
find_package(octomap REQUIRED)

enable_testing()

if(NOT DEFORMD_UNIT_ONLY)
  add_subdirectory(idl)
endif()
add_subdirectory(planner)
add_subdirectory(perception)
if(NOT DEFORMD_UNIT_ONLY)
  add_subdirectory(service)
endif()
add_subdirectory(tests)
if(DEFORMD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(DEFORMD_BUILD_BENCH AND NOT DEFORMD_UNIT_ONLY)
  add_subdirectory(bench)
endif()

# `cmake --build build --target deformd_tests`: every program ctest runs, nothing else (CI builds
# this; `all` adds the benchmarks).
get_property(deformd_test_programs GLOBAL PROPERTY DEFORMD_TEST_PROGRAMS)
add_custom_target(deformd_tests)
add_dependencies(deformd_tests ${deformd_test_programs})
