# Each subcommand is one cmd_<name>.cpp that registers itself.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
voxfuse_add_executable(voxfuse SOURCES main.cpp args.cpp json.cpp progress.cpp ${command_sources}
  DEPS voxfuse::core voxfuse::sim voxfuse::io
       $<TARGET_NAME_IF_EXISTS:voxfuse::fusion> $<TARGET_NAME_IF_EXISTS:voxfuse::registration>
       $<TARGET_NAME_IF_EXISTS:voxfuse::tracking> $<TARGET_NAME_IF_EXISTS:voxfuse::recognition>
       $<TARGET_NAME_IF_EXISTS:voxfuse::outliers> $<TARGET_NAME_IF_EXISTS:voxfuse::stereo>
       $<TARGET_NAME_IF_EXISTS:voxfuse::stereo_mapping>)
target_include_directories(voxfuse PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
install(TARGETS voxfuse RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
