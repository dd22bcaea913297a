# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
find_package(benchmark REQUIRED)
add_executable(mechanics_bench mechanics_bench.cc)
target_link_libraries(mechanics_bench PRIVATE deformd::planner benchmark::benchmark)
deformd_target_defaults(mechanics_bench)
add_executable(roadmap_bench roadmap_bench.cc)
target_link_libraries(roadmap_bench PRIVATE deformd::service benchmark::benchmark)
target_compile_definitions(roadmap_bench PRIVATE DEFORMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
deformd_target_defaults(roadmap_bench)
