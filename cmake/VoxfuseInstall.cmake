include(CMakePackageConfigHelpers)
install(EXPORT voxfuseTargets NAMESPACE voxfuse:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/voxfuse)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/voxfuseConfig.cmake.in
  ${PROJECT_BINARY_DIR}/voxfuseConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/voxfuse)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/voxfuseConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/voxfuseConfig.cmake ${PROJECT_BINARY_DIR}/voxfuseConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/VoxfuseFindOpenVDB.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/voxfuse)
