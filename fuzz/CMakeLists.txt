# libFuzzer targets, one per reader (fuzz_<name>.cpp), built by scripts/fuzz.sh in build-fuzz/ (clang with
# -fsanitize=fuzzer-no-link on every library, so coverage reaches the readers). Seeds: corpus/<name>/.
# scripts/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT VOXFUSE_SANITIZE MATCHES "fuzzer")
  message(FATAL_ERROR "VOXFUSE_BUILD_FUZZERS needs clang and VOXFUSE_SANITIZE with fuzzer-no-link "
                      "(scripts/fuzz.sh configures it)")
endif()
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(voxfuse_fuzz_targets "")
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  voxfuse_add_executable(${name} SOURCES ${source} DEPS voxfuse::io)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND voxfuse_fuzz_targets ${name})
endforeach()
# The argument parser lives in the CLI; its target compiles that one file.
target_sources(fuzz_cli_args PRIVATE ${PROJECT_SOURCE_DIR}/cli/args.cpp)
target_include_directories(fuzz_cli_args PRIVATE ${PROJECT_SOURCE_DIR}/cli)
# Stereo calibration readers live in the stereo module.
if(TARGET voxfuse_stereo)
  target_link_libraries(fuzz_euroc_calib PRIVATE voxfuse::stereo)
  target_link_libraries(fuzz_kitti_calib PRIVATE voxfuse::stereo)
else()
  list(REMOVE_ITEM voxfuse_fuzz_targets fuzz_euroc_calib fuzz_kitti_calib)
  set_target_properties(fuzz_euroc_calib fuzz_kitti_calib PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
add_custom_target(fuzzers DEPENDS ${voxfuse_fuzz_targets})
