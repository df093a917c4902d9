# io is the only module that touches the file system. Sources are globbed so format readers (dem*, geotiff*)
# can be added by dropping a file into src/.
file(GLOB io_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(io
  SOURCES ${io_sources}
  PUBLIC_DEPS voxfuse::core
  PRIVATE_DEPS opencv_core opencv_imgcodecs opencv_imgproc)
target_include_directories(voxfuse_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(voxfuse_io PRIVATE VOXFUSE_VERSION="${PROJECT_VERSION}")
