add_executable(crane_planner main.cpp planner_node.cpp)
target_link_libraries(crane_planner PRIVATE crane_dds_common)
set_target_properties(crane_planner PROPERTIES OUTPUT_NAME crane-planner)
install(TARGETS crane_planner RUNTIME DESTINATION bin)
