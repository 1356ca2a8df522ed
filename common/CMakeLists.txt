# crane_common: the DDS-free core — crane model, planner, controller law, simulator, config.
add_library(crane_common
  src/plan/ramp.cpp
  src/plan/task.cpp
  src/plan/trajectory.cpp
  src/plan/constraints.cpp
  src/plan/pso.cpp
  src/plan/planner.cpp
  src/sim/crane_dynamics.cpp
  src/control/pd_controller.cpp
  src/control/closed_loop.cpp
  src/config/plant_config.cpp
  src/journal/journal.cpp
)
target_include_directories(crane_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crane_common PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
set_target_properties(crane_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
