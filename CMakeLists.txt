cmake_minimum_required(VERSION 3.16)
project(voxfuse VERSION 0.2.0 DESCRIPTION "Sparse volumetric mapping on OpenVDB" LANGUAGES C CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests and examples are built by default only when voxfuse is the top-level project, not inside another's build
# (add_subdirectory / FetchContent). PROJECT_IS_TOP_LEVEL needs CMake 3.21.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(VOXFUSE_IS_TOP_LEVEL ON)
else()
  set(VOXFUSE_IS_TOP_LEVEL OFF)
endif()
# Shared by default (what every build had when OpenVDB's find module set it); installed programs find the
# installed libraries through their RUNPATH (cmake/VoxfuseHelpers.cmake).
option(BUILD_SHARED_LIBS "Build the voxfuse libraries as shared libraries" ON)
option(VOXFUSE_BUILD_TESTS "Build the GoogleTest suite" ${VOXFUSE_IS_TOP_LEVEL})
option(VOXFUSE_BUILD_BENCHMARKS "Build the Google Benchmark programs (need Open3D and PCL as peers)" OFF)
option(VOXFUSE_BUILD_EXAMPLES "Build the example programs" ${VOXFUSE_IS_TOP_LEVEL})
option(VOXFUSE_BUILD_CLI "Build the voxfuse command-line tool" ON)
set(VOXFUSE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
set(VOXFUSE_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real datasets for tests and benchmarks (overridden at run time by the VOXFUSE_DATA_DIR variable)")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(VoxfuseDependencies)
include(VoxfuseHelpers)

# Dependency order: core <- sim, fusion, registration <- recognition; io at the edge; cli on top.
foreach(module core outliers sim io stereo fusion registration recognition)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
if(VOXFUSE_BUILD_CLI)
  add_subdirectory(cli)
endif()
if(VOXFUSE_BUILD_EXAMPLES AND EXISTS ${PROJECT_SOURCE_DIR}/examples/CMakeLists.txt)
  add_subdirectory(examples)
endif()
if(VOXFUSE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(VOXFUSE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
option(VOXFUSE_BUILD_TOOLS "Build the tuning and diagnostic programs in tools/ (not installed)" OFF)
if(VOXFUSE_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

include(VoxfuseInstall)
