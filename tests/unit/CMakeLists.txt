include(GoogleTest)

add_executable(crane_unit_tests
  ramp_test.cpp
  stop_ramp_test.cpp
  trajectory_test.cpp
  planner_test.cpp
  baselines_test.cpp
  dynamics_test.cpp
  closed_loop_test.cpp
  crane_drive_test.cpp
  config_test.cpp
  controller_core_test.cpp
  dispatcher_core_test.cpp
  swing_feedback_test.cpp
  fair_queue_test.cpp
)
target_link_libraries(crane_unit_tests PRIVATE crane_common crane_store GTest::gtest_main)
target_include_directories(crane_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(crane_unit_tests PRIVATE
  CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(crane_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The dispatcher's SQLite job store, on real files in the temporary directory.
find_package(SQLite3 REQUIRED)
add_executable(crane_store_unit_tests job_store_test.cpp)
target_link_libraries(crane_store_unit_tests PRIVATE crane_store SQLite::SQLite3 GTest::gtest_main)
gtest_discover_tests(crane_store_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# cranectl's own modules (the figures drawn with gnuplot, skipped when gnuplot is not on PATH;
# history's times).
add_executable(crane_cranectl_unit_tests plot_test.cpp history_test.cpp ${PROJECT_SOURCE_DIR}/services/cranectl/plot.cpp
  ${PROJECT_SOURCE_DIR}/services/cranectl/history.cpp)
target_link_libraries(crane_cranectl_unit_tests PRIVATE crane_common crane_store nlohmann_json::nlohmann_json
  CLI11::CLI11 GTest::gtest_main)
target_include_directories(crane_cranectl_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/cranectl)
gtest_discover_tests(crane_cranectl_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The offline command-line tool, end to end.
add_test(NAME cranectl_offline
  COMMAND ${CMAKE_COMMAND} -DCRANECTL=$<TARGET_FILE:cranectl> -DCONFIG_DIR=${PROJECT_SOURCE_DIR}/configs
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cranectl_offline_test.cmake)
set_tests_properties(cranectl_offline PROPERTIES LABELS unit)

# dds::validate() of every topic, the safe deserialiser and the service log (need the IDL
# library: only in a DDS build). The log test runs each service executable with a bad flag.
if(TARGET crane_dds_common)
  add_executable(crane_dds_unit_tests dds_validate_test.cpp dds_safe_type_test.cpp dds_security_test.cpp dds_instances_test.cpp dds_discovery_test.cpp dds_tick_test.cpp
    dds_logging_test.cpp)
  target_link_libraries(crane_dds_unit_tests PRIVATE crane_dds_common nlohmann_json::nlohmann_json GTest::gtest_main)
  target_include_directories(crane_dds_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(crane_dds_unit_tests PRIVATE
    CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs"
    CRANE_DISPATCHER_EXE="$<TARGET_FILE:crane_dispatcher>" CRANE_PLANNER_EXE="$<TARGET_FILE:crane_planner>"
    CRANE_CONTROLLER_EXE="$<TARGET_FILE:crane_controller>" CRANE_SIMULATOR_EXE="$<TARGET_FILE:crane_simulator>")
  add_dependencies(crane_dds_unit_tests crane_dispatcher crane_planner crane_controller crane_simulator)
  gtest_discover_tests(crane_dds_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  # Metrics: the exposer on a free loopback port, a bad --metrics, the dispatcher's job counts.
  target_sources(crane_dds_unit_tests PRIVATE dds_metrics_test.cpp
    ${PROJECT_SOURCE_DIR}/services/dispatcher/dispatcher_metrics.cpp)
  target_include_directories(crane_dds_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/dispatcher)
  # The controller's states and move ends, core <-> IDL.
  target_sources(crane_dds_unit_tests PRIVATE dds_crane_states_test.cpp)
endif()
