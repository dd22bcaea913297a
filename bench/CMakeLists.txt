# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
find_package(benchmark REQUIRED)
add_executable(mechanics_bench mechanics_bench.cc)
target_link_libraries(mechanics_bench PRIVATE deformd::planner benchmark::benchmark)
deformd_target_defaults(mechanics_bench)

# scenario_bench: deploy/scenarios/ side by side with the paper, an OMPL baseline and map changes.
find_package(ompl REQUIRED)
# OMPL's CMake config names Boost's shared libraries by path without depending on the packages that
# ship them; a missing one would only show at link time, as a path to a file that is not there.
foreach(ompl_lib IN LISTS OMPL_LIBRARIES)
  if(IS_ABSOLUTE "${ompl_lib}" AND NOT EXISTS "${ompl_lib}")
    get_filename_component(ompl_lib_name "${ompl_lib}" NAME_WE)
    string(REGEX REPLACE "^lib" "" ompl_lib_name "${ompl_lib_name}")
    string(REPLACE "_" "-" ompl_lib_pkg "${ompl_lib_name}")
    message(FATAL_ERROR "OMPL needs ${ompl_lib}, which is not installed: install the Debian "
                        "package lib${ompl_lib_pkg}-dev (deploy/bootstrap.sh does)")
  endif()
endforeach()
find_package(Boost REQUIRED COMPONENTS filesystem system)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_executable(scenario_bench scenario_bench.cc ompl_baseline.cc map_change.cc path_quality.cc
  bench_plot.cc)
target_include_directories(scenario_bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(scenario_bench PRIVATE deformd::service deformd::perception deformd::planner
  octomap ${OMPL_LIBRARIES} Boost::filesystem Boost::system PkgConfig::CAIRO CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(scenario_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(scenario_bench)
deformd_test_program(scenario_bench)  # Its --help and a smoke run are tests.
add_test(NAME scenario_bench_help COMMAND scenario_bench --help)
set_tests_properties(scenario_bench_help PROPERTIES LABELS "integration" TIMEOUT 30)
# workspace_volume_plot: the figure of bench/workspace_volume.sh from its summary.tsv.
add_executable(workspace_volume_plot workspace_volume_plot.cc bench_plot.cc)
target_link_libraries(workspace_volume_plot PRIVATE PkgConfig::CAIRO CLI11::CLI11)
deformd_target_defaults(workspace_volume_plot)
deformd_test_program(workspace_volume_plot)  # Its --help is a test.
add_test(NAME workspace_volume_plot_help COMMAND workspace_volume_plot --help)
set_tests_properties(workspace_volume_plot_help PROPERTIES LABELS "integration" TIMEOUT 30)
# One scenario end to end with tiny settings (a few seconds): every table is printed. Not a timing.
add_test(NAME scenario_bench_smoke
  COMMAND scenario_bench --only plate-hinges --seeds 1 --ompl-seeds 1 --ompl-seconds 0.5
          --deadline-s 10 --changes 1 --minutes 2)
set_tests_properties(scenario_bench_smoke PROPERTIES LABELS "integration" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "deformd against the paper.*OMPL LazyPRM.*OMPL PRM.*Cost of change.*plate-hinges \\| 1\\.0 %")
# stability_margin: how far a Weyl-inequality certificate of stability would reach along a path.
add_executable(stability_margin stability_margin.cc)
target_link_libraries(stability_margin PRIVATE deformd::service CLI11::CLI11)
deformd_target_defaults(stability_margin)
add_executable(roadmap_bench roadmap_bench.cc)
target_link_libraries(roadmap_bench PRIVATE deformd::service benchmark::benchmark)
target_compile_definitions(roadmap_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(roadmap_bench)
add_executable(library_bench library_bench.cc)
target_link_libraries(library_bench PRIVATE deformd::planner deformd::service benchmark::benchmark)
target_compile_definitions(library_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(library_bench)

add_executable(perception_bench perception_bench.cc)
target_link_libraries(perception_bench PRIVATE deformd::perception deformd::harness octomap
  benchmark::benchmark)
target_compile_definitions(perception_bench PRIVATE
  DEFORMD_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
deformd_target_defaults(perception_bench)

# service_bench: reply latency and 500 Hz streaming jitter over DDS beside plain Fast DDS
# ping-pongs of the same messages (a table, not Google Benchmark: it reports distributions).
add_executable(service_bench service_bench.cc)
target_link_libraries(service_bench PRIVATE deformd::service deformd::harness CLI11::CLI11
  nlohmann_json::nlohmann_json)
target_compile_definitions(service_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEFORMD_TEST_DOMAIN_OFFSET=${DEFORMD_TEST_DOMAIN_OFFSET})
deformd_target_defaults(service_bench)

# serve_memory_bench: deformd's planning core serving the plate and the cable on a real scan
# through requests of which a third cannot be solved; peak resident memory against 512 MB.
add_executable(serve_memory_bench serve_memory_bench.cc)
target_link_libraries(serve_memory_bench PRIVATE deformd::service deformd::perception
  deformd::planner octomap CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(serve_memory_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(serve_memory_bench)

# soak_bench: deformd as a child process for a bounded time (20 min by default) under 5 clients
# and a map every 2 s, a tenth of them hostile: lost replies, crashes, resident memory over time.
add_executable(soak_bench soak_bench.cc)
target_link_libraries(soak_bench PRIVATE deformd::service deformd::perception deformd::planner
  deformd::harness octomap CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(soak_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEFORMD_TEST_DOMAIN_OFFSET=${DEFORMD_TEST_DOMAIN_OFFSET} DEFORMD_BIN="$<TARGET_FILE:deformd>")
add_dependencies(soak_bench deformd)
deformd_target_defaults(soak_bench)
deformd_test_program(soak_bench)  # Its short run is a test.
# 20 s of it with a map every second, every other one hostile (so each hostile map goes at least
# once): passes when no reply is missing 60 s past its deadline (a safety net, not a bound),
# deformd never died, answered the scenario's request at the end and exited 0 on SIGTERM.
add_test(NAME soak_bench_smoke
  COMMAND soak_bench --minutes 0.34 --map-period-s 1 --hostile-every 2 --margin-s 60 --warmup-s 5)
set_tests_properties(soak_bench_smoke PROPERTIES LABELS "integration" TIMEOUT 300
  FIXTURES_REQUIRED plate_u_hole_library
  ENVIRONMENT "DEFORMD_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache"
  PASS_REGULAR_EXPRESSION "PASS: no lost reply, no crash, answering at the end")
