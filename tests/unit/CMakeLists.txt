include(GoogleTest)

add_executable(crane_unit_tests
  ramp_test.cpp
  trajectory_test.cpp
  planner_test.cpp
  dynamics_test.cpp
  config_test.cpp
  journal_test.cpp
)
target_link_libraries(crane_unit_tests PRIVATE crane_common GTest::gtest_main)
target_include_directories(crane_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(crane_unit_tests PRIVATE
  CRANE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
gtest_discover_tests(crane_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The offline command-line tool, end to end.
add_test(NAME cranectl_offline
  COMMAND ${CMAKE_COMMAND} -DCRANECTL=$<TARGET_FILE:cranectl> -DCONFIG_DIR=${PROJECT_SOURCE_DIR}/configs
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cranectl_offline_test.cmake)
set_tests_properties(cranectl_offline PROPERTIES LABELS unit)
