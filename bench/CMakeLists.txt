# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
find_package(benchmark REQUIRED)
add_executable(mechanics_bench mechanics_bench.cc)
target_link_libraries(mechanics_bench PRIVATE deformd::planner benchmark::benchmark)
deformd_target_defaults(mechanics_bench)
