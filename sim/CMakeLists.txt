# Ground-truth scenes and virtual sensors; used by tests, the demo and model scanning, never by core.
file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(sim SOURCES ${sim_sources} PUBLIC_DEPS voxfuse::core)
