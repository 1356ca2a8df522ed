add_subdirectory(unit)
if(CRANE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
