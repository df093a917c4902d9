# bench_registration: point-to-SDF tracking speed, and point-to-plane ICP against small_gicp (when its peer folder
# exists) and PCL 1.13 ICP / GICP side by side.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree registration)
set(VOXFUSE_SMALL_GICP_DIR "${PROJECT_SOURCE_DIR}/../shared/peers/small_gicp" CACHE PATH
    "small_gicp peer sources (a folder with a CMakeLists.txt defining small_gicp_peer); its rows need it")
voxfuse_add_executable(bench_registration SOURCES bench_registration.cpp
  DEPS voxfuse::tracking voxfuse::sim voxfuse::io voxfuse_bench_support benchmark::benchmark ${PCL_LIBRARIES})
target_include_directories(bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_registration PRIVATE ${PCL_DEFINITIONS})
if(EXISTS "${VOXFUSE_SMALL_GICP_DIR}/CMakeLists.txt")
  if(NOT TARGET small_gicp_peer)
    add_subdirectory("${VOXFUSE_SMALL_GICP_DIR}" "${CMAKE_BINARY_DIR}/peers/small_gicp")
    get_target_property(_small_gicp_include small_gicp_peer INTERFACE_INCLUDE_DIRECTORIES)
    # Its headers are a peer's: included as system headers so our warning flags do not apply to them.
    set_property(TARGET small_gicp_peer APPEND PROPERTY INTERFACE_SYSTEM_INCLUDE_DIRECTORIES ${_small_gicp_include})
  endif()
  target_link_libraries(bench_registration PRIVATE small_gicp_peer)
  target_compile_definitions(bench_registration PRIVATE VOXFUSE_HAVE_SMALL_GICP=1)
  message(STATUS "bench_registration: small_gicp peer found in ${VOXFUSE_SMALL_GICP_DIR}, its rows enabled")
else()
  message(STATUS "bench_registration: small_gicp peer not found in ${VOXFUSE_SMALL_GICP_DIR} "
                 "(set VOXFUSE_SMALL_GICP_DIR), building without its rows")
endif()
