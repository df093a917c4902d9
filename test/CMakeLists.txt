find_package(GTest REQUIRED)
include(GoogleTest)

add_library(voxfuse_test_support INTERFACE)
target_include_directories(voxfuse_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(voxfuse_test_support INTERFACE VOXFUSE_DEFAULT_DATA_DIR="${VOXFUSE_DATA_DIR}")

# voxfuse_add_test(<name> SOURCES ... DEPS ... [LABELS ...]): one GoogleTest executable, its cases in ctest.
# Label "slow" marks cases the sanitizer build skips.
function(voxfuse_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  voxfuse_add_executable(${name} SOURCES ${ARG_SOURCES} DEPS ${ARG_DEPS} voxfuse_test_support GTest::gtest_main)
  set(labels ${ARG_LABELS})
  if(NOT labels)
    set(labels fast)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS "${labels}" TIMEOUT 900 DISCOVERY_TIMEOUT 120)
endfunction()

set(VOXFUSE_TEST_MODULES "core;outliers;sim;io;stereo;fusion;registration;recognition;cli;python" CACHE STRING
    "Which test/<module> folders to build (the sanitizer run uses a subset to fit CI's time)")
foreach(module ${VOXFUSE_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
