include(GoogleTest)

add_executable(crane_unit_tests
  ramp_test.cpp
  stop_ramp_test.cpp
  trajectory_test.cpp
  planner_test.cpp
  baselines_test.cpp
  dynamics_test.cpp
  dynamics_3d_test.cpp
  path_plan_test.cpp
  closed_loop_test.cpp
  crane_drive_test.cpp
  config_test.cpp
  controller_core_test.cpp
  controller_bridge_test.cpp
  controller_route_test.cpp
  dispatcher_core_test.cpp
  dispatcher_parts_test.cpp
  store_records_test.cpp
  effect_queue_test.cpp
  swing_feedback_test.cpp
  fair_queue_test.cpp
  numeric_test.cpp
  text_test.cpp
  route_test.cpp
  route_closed_loop_test.cpp
)
target_link_libraries(crane_unit_tests PRIVATE crane_common crane_store GTest::gtest_main)
target_include_directories(crane_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
# The checkout's paths go only to the sources that use them: an object whose flags name the
# checkout cannot come from ccache for another checkout, the others can (CMakeLists.txt).
set_property(SOURCE config_test.cpp swing_feedback_test.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(crane_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The dispatcher's SQLite job store, on real files in the temporary directory.
find_package(SQLite3 REQUIRED)
add_executable(crane_store_unit_tests job_store_test.cpp)
target_link_libraries(crane_store_unit_tests PRIVATE crane_store SQLite::SQLite3 GTest::gtest_main)
gtest_discover_tests(crane_store_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# cranectl's own modules (the figures drawn with gnuplot, skipped when gnuplot is not on PATH;
# history's times).
add_executable(crane_cranectl_unit_tests plot_test.cpp history_test.cpp)
target_link_libraries(crane_cranectl_unit_tests PRIVATE crane_cranectl_modules crane_common crane_store
  nlohmann_json::nlohmann_json CLI11::CLI11 GTest::gtest_main)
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
  # (paths only where used, as above)
  set_property(SOURCE dds_discovery_test.cpp dds_instances_test.cpp dds_logging_test.cpp dds_metrics_test.cpp
    APPEND PROPERTY COMPILE_DEFINITIONS CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  set_property(SOURCE dds_logging_test.cpp APPEND PROPERTY COMPILE_DEFINITIONS
    CRANE_DISPATCHER_EXE="$<TARGET_FILE:crane_dispatcher>" CRANE_PLANNER_EXE="$<TARGET_FILE:crane_planner>"
    CRANE_CONTROLLER_EXE="$<TARGET_FILE:crane_controller>" CRANE_SIMULATOR_EXE="$<TARGET_FILE:crane_simulator>")
  set_property(SOURCE dds_metrics_test.cpp APPEND PROPERTY COMPILE_DEFINITIONS
    CRANE_PLANNER_EXE="$<TARGET_FILE:crane_planner>")
  add_dependencies(crane_dds_unit_tests crane_dispatcher crane_planner crane_controller crane_simulator)
  gtest_discover_tests(crane_dds_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  # Metrics: the exposer on a free loopback port, a bad --metrics, the dispatcher's job counts.
  target_sources(crane_dds_unit_tests PRIVATE dds_metrics_test.cpp
    ${PROJECT_SOURCE_DIR}/services/dispatcher/dispatcher_metrics.cpp)
  target_include_directories(crane_dds_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/dispatcher)
  # The controller's states and move ends, core <-> IDL.
  target_sources(crane_dds_unit_tests PRIVATE dds_crane_states_test.cpp)
endif()

# The reason codes: the list in crane/dispatch/reason_codes.h against the table in idl/README.md
# and the codes the sources under common/src and services emit (read from the source tree).
add_executable(crane_reason_codes_unit_tests reason_codes_test.cpp)
target_link_libraries(crane_reason_codes_unit_tests PRIVATE crane_common GTest::gtest_main)
target_compile_definitions(crane_reason_codes_unit_tests PRIVATE CRANE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(crane_reason_codes_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
