# IDL -> C++ with fastddsgen, at build time, into the build tree only. Target: crane_idl.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(CRANE_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/crane.idl)
set(CRANE_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(CRANE_IDL_SOURCES "")

foreach(idl IN LISTS CRANE_IDL_FILES)
  get_filename_component(name ${idl} NAME_WE)
  set(outputs
      ${CRANE_IDL_OUT}/crane_dds/${name}.h
      ${CRANE_IDL_OUT}/crane_dds/${name}.cxx
      ${CRANE_IDL_OUT}/crane_dds/${name}PubSubTypes.h
      ${CRANE_IDL_OUT}/crane_dds/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CRANE_IDL_OUT}/crane_dds
    COMMAND ${FASTDDSGEN} -replace -d ${CRANE_IDL_OUT}/crane_dds ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND CRANE_IDL_SOURCES ${outputs})
endforeach()

add_library(crane_idl STATIC ${CRANE_IDL_SOURCES})
# Generated code: includes itself as "crane.h"; users include "crane_dds/crane.h".
target_include_directories(crane_idl PUBLIC ${CRANE_IDL_OUT} PRIVATE ${CRANE_IDL_OUT}/crane_dds)
target_link_libraries(crane_idl PUBLIC fastrtps fastcdr)
set_target_properties(crane_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
