# libFuzzer targets, one per reader (fuzz_<name>.cpp), built by scripts/fuzz.sh in build-fuzz/ (clang, ASan + UBSan).
# The targets and the libraries they link (core, io, stereo) get libFuzzer's coverage (-fsanitize=fuzzer-no-link), so
# it reaches the readers; other modules in the same tree (a test build, say) stay plain ASan + UBSan.
# Seeds: corpus/<name>/.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT VOXFUSE_SANITIZE MATCHES "address")
  message(FATAL_ERROR "VOXFUSE_BUILD_FUZZERS needs clang and VOXFUSE_SANITIZE with address "
                      "(scripts/fuzz.sh configures it)")
endif()
foreach(library voxfuse_core voxfuse_io voxfuse_stereo)
  if(TARGET ${library})
    target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
endforeach()
file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(voxfuse_fuzz_targets "")
foreach(source ${fuzz_sources})
  get_filename_component(name ${source} NAME_WE)
  voxfuse_add_executable(${name} SOURCES ${source} DEPS voxfuse::io)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link)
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
