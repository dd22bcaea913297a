# Settings every deformd target shares: warnings as errors for our own code, optional sanitizers.

include(GoogleTest)

function(deformd_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror)
  if(DEFORMD_SANITIZE)
    # float-cast-overflow: a double beyond an integer's range converted to it, which clang's
    # "undefined" checks and GCC's does not.
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined,float-cast-overflow
                                             -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined,float-cast-overflow)
  endif()
  if(DEFORMD_FUZZ)  # coverage for libFuzzer in every target; the fuzz targets add its main
    # GCC-only pragmas in our sources are no error under clang.
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link -Wno-unknown-warning-option)
  endif()
endfunction()

# Libraries get the sanitizer flags on their link interface too, so every executable that links
# them is instrumented at link time.
function(deformd_library target)
  deformd_target_defaults(${target})
  if(DEFORMD_SANITIZE)
    target_link_options(${target} INTERFACE -fsanitize=address,undefined,float-cast-overflow)
  endif()
endfunction()

# deformd_test_program(target ...): programs that ctest runs (test executables and what they
# start), built by the `deformd_tests` target: what CI builds, rather than every benchmark.
function(deformd_test_program)
  set_property(GLOBAL APPEND PROPERTY DEFORMD_TEST_PROGRAMS ${ARGN})
endfunction()

# deformd_add_test(NAME name SOURCES a.cc ... LIBS lib ... LABELS unit|integration [TIMEOUT s]
#                  [PROFILES udp_loopback shm] [EACH_TEST] [FIXTURES fixture ...]
#                  [PROGRAMS program ...])
# With PROFILES, the test runs once per Fast DDS profile of deploy/fastdds/ (ctest names
# name_udp_loopback, name_shm), with FASTRTPS_DEFAULT_PROFILES_FILE naming that profile.
# EACH_TEST: every gtest TEST is its own ctest entry (name[_profile].Suite.Test, found when ctest
# starts), so that ctest -j runs them side by side and times each alone; each must then use its
# own DDS domain id. FIXTURES: ctest fixtures the tests require (FIXTURES_REQUIRED).
# PROGRAMS: programs of this build that the test starts, built before it; each one's path is the
# macro <PROGRAM>_BIN (deformd: DEFORMD_BIN, plan_client: PLAN_CLIENT_BIN).
# Every test links the tests' shared code (tests/support, deformd::harness) and knows the build
# tree's test cache, where the library fixtures put their libraries, as DEFORMD_TEST_CACHE_DIR.
function(deformd_add_test)
  cmake_parse_arguments(T "EACH_TEST" "NAME;TIMEOUT"
                        "SOURCES;LIBS;LABELS;PROFILES;FIXTURES;PROGRAMS" ${ARGN})
  # The sanitizer build (DEFORMD_UNIT_ONLY) runs only unit tests: don't spend CI time compiling others.
  if(DEFORMD_UNIT_ONLY AND NOT "unit" IN_LIST T_LABELS)
    return()
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  deformd_target_defaults(${T_NAME})
  deformd_test_program(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} deformd::harness GTest::gtest
                        GTest::gtest_main)
  target_compile_definitions(${T_NAME} PRIVATE
    DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEFORMD_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
    DEFORMD_TEST_CACHE_DIR="${DEFORMD_TEST_CACHE_DIR}"
    DEFORMD_TEST_DOMAIN_OFFSET=${DEFORMD_TEST_DOMAIN_OFFSET})
  foreach(program IN LISTS T_PROGRAMS)
    string(TOUPPER ${program} macro)
    target_compile_definitions(${T_NAME} PRIVATE ${macro}_BIN="$<TARGET_FILE:${program}>")
    add_dependencies(${T_NAME} ${program})
  endforeach()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(variants "")
  set(environments "")
  if(T_PROFILES)
    foreach(profile IN LISTS T_PROFILES)
      set(file ${PROJECT_SOURCE_DIR}/deploy/fastdds/${profile}.xml)
      if(NOT EXISTS ${file})
        message(FATAL_ERROR "deformd_add_test(${T_NAME}): no Fast DDS profile ${file}")
      endif()
      list(APPEND variants ${T_NAME}_${profile})
      list(APPEND environments "FASTRTPS_DEFAULT_PROFILES_FILE=${file}")
    endforeach()
  else()
    set(variants ${T_NAME})
    set(environments "")
  endif()
  # gtest's TempDir() in this build tree, not /tmp: two checkouts running their tests at once
  # (DEFORMD_TEST_DOMAIN_OFFSET) then never share a test's files.
  set(temp_dir ${CMAKE_BINARY_DIR}/test-tmp)
  file(MAKE_DIRECTORY ${temp_dir})
  foreach(variant environment IN ZIP_LISTS variants environments)
    set(properties LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
      ENVIRONMENT_MODIFICATION "TEST_TMPDIR=set:${temp_dir}/")
    if(environment)
      list(APPEND properties ENVIRONMENT "${environment}")
    endif()
    if(T_FIXTURES)
      list(APPEND properties FIXTURES_REQUIRED "${T_FIXTURES}")
    endif()
    if(T_EACH_TEST)
      gtest_discover_tests(${T_NAME} TEST_PREFIX "${variant}." DISCOVERY_MODE PRE_TEST
        DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
    else()
      add_test(NAME ${variant} COMMAND ${T_NAME})
      set_tests_properties(${variant} PROPERTIES ${properties})
    endif()
  endforeach()
endfunction()
