# crane_dds_common: participant set-up (loopback profile, domain id), topic QoS table, typed
# writers/readers, IDL <-> core conversions and the common service main().
# standalone Asio (libasio-dev) is header-only: no CMake package, just the definitions below.
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # reads the DDS Security files at start-up (src/security.cpp)
find_package(spdlog REQUIRED)   # the service log (src/logging.cpp; Debian libspdlog-dev)
find_package(prometheus-cpp CONFIG REQUIRED)  # --metrics: the exposer and registry (src/metrics.cpp)

file(READ ${PROJECT_SOURCE_DIR}/configs/loopback-profile.xml CRANE_LOOPBACK_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/loopback-profile.xml)
configure_file(src/loopback_profile.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/loopback_profile.cpp @ONLY)

# The DDS Security files and properties (OpenSSL), on their own so that test tools that must not
# link the generated types (tests/integration/hostile_peer.cpp) can take an identity too.
add_library(crane_dds_security STATIC src/security.cpp)
target_include_directories(crane_dds_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crane_dds_security PUBLIC crane_common fastrtps OpenSSL::Crypto)

add_library(crane_dds_common STATIC
  src/participant.cpp
  src/log_line.cpp
  src/logging.cpp
  src/topics.cpp
  src/convert.cpp
  src/validate.cpp
  src/service.cpp
  src/metrics.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/loopback_profile.cpp)
target_include_directories(crane_dds_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(crane_dds_common PUBLIC ASIO_STANDALONE ASIO_NO_DEPRECATED
  # aligned_new/aligned_delete via operator new/delete: matching pairs for AddressSanitizer
  ASIO_DISABLE_STD_ALIGNED_ALLOC)
target_link_libraries(crane_dds_common PUBLIC crane_idl crane_common CLI11::CLI11 Threads::Threads crane_dds_security)
target_link_libraries(crane_dds_common PRIVATE spdlog::spdlog nlohmann_json::nlohmann_json)
target_link_libraries(crane_dds_common PRIVATE prometheus-cpp::pull prometheus-cpp::core)
