add_subdirectory(unit)
# integration before bench: crane_scale_bench links the integration fixture (crane_it_fixture).
if(TARGET crane_idl AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
if(CRANE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CRANE_FUZZ)
  add_subdirectory(fuzz)
endif()
# Deployment: the container stack (label deploy) and the Discovery Server set-up (label dds);
# tests/deploy/CMakeLists.txt registers each only where its tools are installed.
if(TARGET crane_client AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/deploy/CMakeLists.txt)
  add_subdirectory(deploy)
endif()
# DDS Security (label security): the services secured, strangers and bad files refused.
if(TARGET crane_client AND TARGET crane_hostile_peer)
  add_subdirectory(security)
endif()
# Prometheus metrics (label metrics): the services scraped by a Prometheus server on loopback.
if(TARGET crane_dds_common AND TARGET cranectl)
  add_subdirectory(metrics)
endif()
# Vendor interop (label interop): a Cyclone DDS MES client against the services; registered only
# where Cyclone DDS is installed (tests/interop/CMakeLists.txt).
if(TARGET crane_idl AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/interop/CMakeLists.txt)
  add_subdirectory(interop)
endif()
