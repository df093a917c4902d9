# stereo: calibration readers, rectification, disparity (voxfuse's census + semi-global matcher and OpenCV's
# BM / SGBM), depth and points with covariance. OpenCV stays private: the headers use voxfuse's image types.
file(GLOB stereo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(stereo
  SOURCES ${stereo_sources}
  PUBLIC_DEPS voxfuse::core
  PRIVATE_DEPS voxfuse::io opencv_core opencv_imgproc opencv_calib3d opencv_imgcodecs opencv_video yaml-cpp)
target_include_directories(voxfuse_stereo PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# stereo_mapping: stereo depth into the volume (weighted fusion) and the stereo odometry pipelines on fusion and
# registration (and recognition: keypoints, SHOT, RANSAC for the keypoint pipelines; Ceres for the bundle
# adjustment), so the matcher itself stays on core.
if(TARGET voxfuse_tracking)
  file(GLOB stereo_mapping_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mapping/*.cpp)
  voxfuse_add_library(stereo_mapping
    SOURCES ${stereo_mapping_sources}
    PUBLIC_DEPS voxfuse::stereo voxfuse::fusion voxfuse::registration voxfuse::tracking voxfuse::recognition
    PRIVATE_DEPS opencv_core opencv_features2d opencv_calib3d yaml-cpp Ceres::ceres)
endif()
