# Benchmarks: built with the project, run by hand (never by CI):
#   build/tests/bench/crane_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
find_package(benchmark REQUIRED)
add_executable(crane_bench plan_bench.cpp)
target_link_libraries(crane_bench PRIVATE crane_common benchmark::benchmark)
target_include_directories(crane_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
