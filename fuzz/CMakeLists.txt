# libFuzzer targets under AddressSanitizer + UndefinedBehaviorSanitizer (DEFORMD_FUZZ, clang):
# the OctoMap decoder and map intake, the plan request's validation, the library and roadmap file
# loaders. `ctest -L fuzz` writes the seed corpora (geb079, small hostile trees, a library and a
# roadmap) and runs each target for DEFORMD_FUZZ_SECONDS; deploy/fuzz.sh runs them for longer.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "DEFORMD_FUZZ needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++-14")
endif()
set(DEFORMD_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz test runs its target")
set(DEFORMD_GEB079 ${PROJECT_SOURCE_DIR}/data/octomap/geb079.bt CACHE FILEPATH
    "The OctoMap file of the decoder's seed corpus")
if(EXISTS ${PROJECT_SOURCE_DIR}/data/octomap/geb079.bt)
  set(DEFORMD_GEB079 ${PROJECT_SOURCE_DIR}/data/octomap/geb079.bt CACHE FILEPATH "" FORCE)
endif()

function(deformd_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  set(exe ${name}_fuzz)
  add_executable(${exe} ${F_SOURCES})
  deformd_target_defaults(${exe})
  target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${exe} PRIVATE ${F_LIBS})
  add_test(NAME fuzz_${name}
    COMMAND ${exe} -max_total_time=${DEFORMD_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 ${CMAKE_BINARY_DIR}/fuzz-corpus/${name})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz FIXTURES_REQUIRED fuzz_corpus
    TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  set_property(GLOBAL APPEND PROPERTY DEFORMD_FUZZ_TARGETS ${exe})
endfunction()

deformd_fuzz_target(octomap_decoder SOURCES octomap_decoder_fuzz.cc
  LIBS deformd::perception)
# plan_request.cc is the daemon's: its library is linked, the file is not compiled again here.
deformd_fuzz_target(plan_request SOURCES plan_request_fuzz.cc LIBS deformd::daemon)
deformd_fuzz_target(library_file SOURCES library_file_fuzz.cc LIBS deformd::planner)
deformd_fuzz_target(roadmap_file SOURCES roadmap_file_fuzz.cc LIBS deformd::planner)

add_executable(deformd_fuzz_seeds write_seeds.cc)
deformd_target_defaults(deformd_fuzz_seeds)
target_link_libraries(deformd_fuzz_seeds PRIVATE deformd::perception deformd::planner)
add_test(NAME fuzz_seeds
  COMMAND deformd_fuzz_seeds ${CMAKE_BINARY_DIR}/fuzz-corpus ${DEFORMD_GEB079})
set_tests_properties(fuzz_seeds PROPERTIES LABELS fuzz FIXTURES_SETUP fuzz_corpus)

get_property(deformd_fuzz_targets GLOBAL PROPERTY DEFORMD_FUZZ_TARGETS)
add_custom_target(deformd_fuzz)
add_dependencies(deformd_fuzz deformd_fuzz_seeds ${deformd_fuzz_targets})
