# crane_common: the DDS-free core — crane model, planner, controller law, simulator, config.
find_package(Threads REQUIRED)  # the job store's writer thread
find_package(SQLite3 REQUIRED)  # the dispatcher's job store
add_library(crane_common
  src/plan/ramp.cpp
  src/plan/stop_ramp.cpp
  src/plan/task.cpp
  src/plan/trajectory.cpp
  src/plan/constraints.cpp
  src/plan/pso.cpp
  src/plan/planner.cpp
  src/plan/path_plan.cpp
  src/plan/baselines.cpp
  src/plan/floor_stub.cpp  # TEMPORARY: helper A's floor.cpp replaces it at the merge
  src/sim/crane_dynamics.cpp
  src/sim/crane_dynamics_3d.cpp
  src/sim/crane_drive.cpp
  src/control/pd_controller.cpp
  src/control/stability.cpp
  src/control/closed_loop.cpp
  src/control/controller_core.cpp
  src/config/plant_config.cpp
  src/dispatch/dispatcher_core.cpp src/dispatch/intake.cpp src/dispatch/scheduling.cpp
  src/dispatch/execution.cpp src/dispatch/health.cpp src/dispatch/stops.cpp src/dispatch/endings.cpp
  src/dispatch/restore.cpp src/dispatch/lane.cpp src/dispatch/phase.cpp src/dispatch/resolve.cpp
  src/dispatch/effect_queue.cpp src/dispatch/store_records.cpp
  src/util/text.cpp
)
target_include_directories(crane_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crane_common PUBLIC Eigen3::Eigen Threads::Threads PRIVATE yaml-cpp nlohmann_json::nlohmann_json)
set_target_properties(crane_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

# crane_store: the dispatcher's SQLite job store and its writer thread (the dispatcher, cranectl
# history, the tests).
add_library(crane_store src/store/job_store.cpp src/store/store_writer.cpp)
target_include_directories(crane_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crane_store PUBLIC crane_common Threads::Threads PRIVATE SQLite::SQLite3)
set_target_properties(crane_store PROPERTIES POSITION_INDEPENDENT_CODE ON)
