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

# Scale bench (issue 12): N cranes hosted by one simulator and one controller process, one
# dispatcher, one planner, one job per crane at once. Run by hand:
#   build/tests/bench/crane_scale_bench --cranes 20
#   build/tests/bench/crane_scale_bench --sweep 10,20,30,40,50 --control-hz 250 --telemetry-hz 250
# CTest runs a small version (5 cranes) with --check.
if(TARGET crane_it_fixture)
  # crane_it_fixture: tests/integration's service fixture (its include directory and CRANE_IT_*).
  add_executable(crane_scale_bench scale_bench.cpp)
  target_link_libraries(crane_scale_bench PRIVATE crane_it_fixture crane_client GTest::gtest)
  target_compile_definitions(crane_scale_bench PRIVATE
    CRANE_BENCH_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    CRANE_BENCH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_dependencies(crane_scale_bench crane_dispatcher crane_planner crane_controller crane_simulator)
  # Five cranes in one simulator and one controller process, at 500 Hz control and 250 Hz
  # telemetry (the rates of the several-cranes reliability test, for a loaded CI machine).
  add_test(NAME integration.ScaleFiveCranesHostedInOneProcess
    COMMAND crane_scale_bench --cranes 5 --control-hz 500 --telemetry-hz 250 --check)
  set_tests_properties(integration.ScaleFiveCranesHostedInOneProcess PROPERTIES
    ENVIRONMENT "CRANE_DOMAIN_ID=66;SKIP_DEFAULT_XML_FILE=1"
    TIMEOUT 240
    RUN_SERIAL TRUE
    LABELS "integration;dds")
  # The same five cranes, each on a bridge, each with a diagonal job (the 3-D crane model).
  add_test(NAME integration.ScaleFiveBridgeCranesHostedInOneProcess
    COMMAND crane_scale_bench --cranes 5 --control-hz 500 --telemetry-hz 250 --bridge --check)
  set_tests_properties(integration.ScaleFiveBridgeCranesHostedInOneProcess PROPERTIES
    ENVIRONMENT "CRANE_DOMAIN_ID=67;SKIP_DEFAULT_XML_FILE=1"
    TIMEOUT 240
    RUN_SERIAL TRUE
    LABELS "integration;dds")

  # DDS benchmark (not a CTest test): submit → executing and telemetry latency, open and secured.
  # Build and run `crane_dds_bench`, or `cmake --build . -t run_dds_bench`.
  add_executable(crane_dds_bench dds_bench.cpp)
  target_link_libraries(crane_dds_bench PRIVATE crane_it_fixture crane_client GTest::gtest)
  add_dependencies(crane_dds_bench crane_dispatcher crane_planner crane_controller crane_simulator)
  add_custom_target(run_dds_bench COMMAND crane_dds_bench DEPENDS crane_dds_bench USES_TERMINAL)

  # Soak benchmark (issue 11; not a CTest test): 20 000 executed and rejected jobs through DDS, the
  # dispatcher's RSS, store size and throughput. `crane_soak_bench`, or `cmake --build . -t run_soak_bench`.
  add_executable(crane_soak_bench soak_bench.cpp)
  target_link_libraries(crane_soak_bench PRIVATE crane_it_fixture crane_client GTest::gtest)
  add_dependencies(crane_soak_bench crane_dispatcher crane_planner crane_controller crane_simulator)
  add_custom_target(run_soak_bench COMMAND crane_soak_bench DEPENDS crane_soak_bench USES_TERMINAL)
endif()
