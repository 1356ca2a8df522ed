add_executable(cranectl main.cpp offline.cpp plot.cpp history.cpp)
target_link_libraries(cranectl PRIVATE crane_common crane_store nlohmann_json::nlohmann_json CLI11::CLI11)
if(TARGET crane_client)
  # submit / status / watch / cancel over DDS
  target_sources(cranectl PRIVATE dds_commands.cpp)
  target_link_libraries(cranectl PRIVATE crane_client)
  target_compile_definitions(cranectl PRIVATE CRANECTL_WITH_DDS=1)
endif()
install(TARGETS cranectl RUNTIME DESTINATION bin)
