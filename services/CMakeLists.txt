# The DDS layer (crane_idl exists when CRANE_BUILD_DDS is on and idl/ is present), then
# cranectl, which links the DDS client when it is there.
if(TARGET crane_idl)
  add_subdirectory(dds_common)
  add_subdirectory(crane_client)
  add_subdirectory(planner)
  add_subdirectory(controller)
  add_subdirectory(simulator)
  add_subdirectory(dispatcher)
endif()
add_subdirectory(cranectl)
