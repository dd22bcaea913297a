# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
find_package(benchmark REQUIRED)

add_executable(perception_bench perception_bench.cc)
target_link_libraries(perception_bench PRIVATE deformd::perception octomap benchmark::benchmark)
target_include_directories(perception_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/perception)
target_compile_definitions(perception_bench PRIVATE
  DEFORMD_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
deformd_target_defaults(perception_bench)
