# The figures (gnuplot) and the job history: cranectl's modules that its unit tests
# (tests/unit) link as well, compiled once for both.
add_library(crane_cranectl_modules STATIC plot.cpp history.cpp)
target_include_directories(crane_cranectl_modules PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(crane_cranectl_modules PUBLIC crane_common crane_store nlohmann_json::nlohmann_json
  CLI11::CLI11)
add_executable(cranectl main.cpp offline.cpp)
target_sources(cranectl PRIVATE locations.cpp)  # cranectl locations: the plant's floor
target_link_libraries(cranectl PRIVATE crane_cranectl_modules crane_common crane_store
  nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET crane_client)
  # submit / status / watch / cancel over DDS
  target_sources(cranectl PRIVATE dds_commands.cpp)
  target_link_libraries(cranectl PRIVATE crane_client)
  target_compile_definitions(cranectl PRIVATE CRANECTL_WITH_DDS=1)
endif()
install(TARGETS cranectl RUNTIME DESTINATION bin)
