# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
find_package(benchmark REQUIRED)
add_executable(mechanics_bench mechanics_bench.cc)
target_link_libraries(mechanics_bench PRIVATE deformd::planner benchmark::benchmark)
deformd_target_defaults(mechanics_bench)

add_executable(library_bench library_bench.cc)
target_link_libraries(library_bench PRIVATE deformd::planner deformd::service benchmark::benchmark)
target_compile_definitions(library_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(library_bench)
