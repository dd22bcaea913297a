# benchmarks: Google Benchmark micro benchmarks and the scenario benchmark
