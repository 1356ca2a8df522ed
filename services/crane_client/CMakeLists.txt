# crane_client: the DDS client side of cranectl (submit / status / watch / cancel) as a library.
add_library(crane_client STATIC src/client.cpp src/commands.cpp)
target_include_directories(crane_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crane_client PUBLIC crane_dds_common nlohmann_json::nlohmann_json)
