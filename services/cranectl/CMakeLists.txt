add_executable(cranectl main.cpp offline.cpp)
target_link_libraries(cranectl PRIVATE crane_common nlohmann_json::nlohmann_json CLI11::CLI11)
