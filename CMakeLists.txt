cmake_minimum_required(VERSION 3.25)
project(crane_automation VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# -Werror is for CI and developers (deploy/run-tests.sh and deploy/run-sanitizers.sh turn it on):
# a user's build must not fail on a warning that one compiler version gets wrong.
option(CRANE_WERROR "Treat warnings as errors" OFF)
option(CRANE_BUILD_TESTS "Build unit and integration tests" ON)
option(CRANE_BUILD_BENCH "Build benchmarks" ON)
option(CRANE_BUILD_DDS "Build the DDS services (needs Fast DDS and fastddsgen)" ON)
option(CRANE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

# A compiler cache when there is one (deploy/install-deps.sh installs ccache): the CI phases and
# rebuilds on one machine share objects. CCACHE_BASEDIR makes paths relative to the source tree,
# so two checkouts of one commit share them too. CRANE_CCACHE=OFF builds without it.
option(CRANE_CCACHE "Compile through ccache when it is installed" ON)
if(CRANE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(CRANE_CCACHE_PROGRAM ccache)
  if(CRANE_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER
        ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
        ${CRANE_CCACHE_PROGRAM})
  endif()
endif()

add_compile_options(-Wall -Wextra)
if(CRANE_WERROR)
  add_compile_options(-Werror)
  # GCC 12 reports a false -Wrestrict inside std::string at -O3 (GCC bug 105329; seen in
  # common/src/plan/task.cpp): it stays a warning, so that a Release build compiles with -Werror.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-error=restrict)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(common)
if(CRANE_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/idl/CMakeLists.txt)
  add_subdirectory(idl)
endif()
add_subdirectory(services)

if(CRANE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Installed layout (used by the container image): bin/ with the services and cranectl,
# share/crane/configs/ with the plant files and the loopback profile.
install(DIRECTORY configs/ DESTINATION share/crane/configs)
