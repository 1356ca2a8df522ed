# Benchmarks: built with the project, run by hand (never by CI):
#   build/tests/bench/crane_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)
add_executable(crane_bench plan_bench.cpp)
target_link_libraries(crane_bench PRIVATE crane_common benchmark::benchmark)
target_include_directories(crane_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# Robustness bench (plant ≠ model, swing feedback): a table, not a timing. Run by hand:
#   build/tests/bench/crane_robustness_bench [--markdown]
add_executable(crane_robustness_bench robustness_bench.cpp)
target_link_libraries(crane_robustness_bench PRIVATE crane_common)
target_compile_definitions(crane_robustness_bench PRIVATE CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
