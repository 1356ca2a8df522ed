# libFuzzer targets (clang only): configure with -DCRANE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++.
# Each target links the core built with the same sanitizers; seed corpora live in corpus/<target>.
# Run one for a bounded time:  build-fuzz/tests/fuzz/fuzz_plant_config -max_total_time=60 \
#                                  tests/fuzz/corpus/plant_config
# deploy/run-fuzzers.sh builds and runs them all.
foreach(target plant_config job store_records)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE crane_common crane_store)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()

# One fuzzer per DDS topic type (a DDS build only: they need the IDL library): fuzz_topic.cpp
# compiled with CRANE_FUZZ_TOPIC=<type>. Their seed corpora are written at run time by
# fuzz_topic_seeds DIR (valid samples of every topic, serialised as Fast DDS sends them).
if(TARGET crane_dds_common)
  set(CRANE_FUZZ_TOPICS JobRequest JobStatus StopCommand ResetCommand LoadHandling PlanRequest Plan Telemetry
      ActuatorCommand ControllerStatus PlannerStatus DispatcherStatus)
  foreach(topic IN LISTS CRANE_FUZZ_TOPICS)
    add_executable(fuzz_topic_${topic} fuzz_topic.cpp)
    target_compile_definitions(fuzz_topic_${topic} PRIVATE CRANE_FUZZ_TOPIC=${topic})
    target_link_libraries(fuzz_topic_${topic} PRIVATE crane_dds_common)
    target_compile_options(fuzz_topic_${topic} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_topic_${topic} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # The plan request fuzzer also runs the planner node's answer (a pure function of the request).
  target_sources(fuzz_topic_PlanRequest PRIVATE ${PROJECT_SOURCE_DIR}/services/planner/planner_node.cpp)
  target_include_directories(fuzz_topic_PlanRequest PRIVATE ${PROJECT_SOURCE_DIR}/services/planner)
  target_compile_definitions(fuzz_topic_PlanRequest PRIVATE CRANE_FUZZ_PLANNER_NODE)

  add_executable(fuzz_topic_seeds topic_seeds.cpp)
  target_link_libraries(fuzz_topic_seeds PRIVATE crane_dds_common)
endif()
