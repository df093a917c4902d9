# Calibration readers, rectification, matchers (voxfuse, OpenCV BM / SGBM) on real Middlebury pairs, depth.
voxfuse_add_test(test_stereo
  SOURCES test_calibration.cpp test_disparity.cpp test_depth.cpp
  DEPS voxfuse::stereo voxfuse::io voxfuse::core opencv_features2d opencv_imgproc opencv_imgcodecs opencv_core)
# slow: the disparity offset measured from the real KITTI clips' motion, against ground truth (~8 s idle in
# Release, 18 s under load; LK tracking of 10-frame clips, minutes under the sanitizers)
voxfuse_add_test(test_disparity_offset SOURCES test_disparity_offset.cpp
  DEPS voxfuse::stereo voxfuse::io voxfuse::core LABELS slow)
# Stereo depth into the map (weights, a KITTI clip fused with ground-truth poses, elevation map).
if(TARGET voxfuse_stereo_mapping)
  # slow: 20 KITTI frames matched and fused (~8 s idle in Release, minutes under the sanitizers)
  voxfuse_add_test(test_stereo_fusion SOURCES test_stereo_fusion.cpp
    DEPS voxfuse::stereo_mapping voxfuse::stereo voxfuse::io voxfuse::core LABELS slow)
  # EstimationFromStereo's window refinement (a private header of stereo/mapping), synthetic, fast
  voxfuse_add_test(test_pose_window SOURCES test_pose_window.cpp DEPS voxfuse::stereo_mapping voxfuse::core)
  target_include_directories(test_pose_window PRIVATE ${PROJECT_SOURCE_DIR}/stereo/mapping)
  # AdjustmentFromStereo's bundle adjustment (a private header of stereo/mapping), synthetic, fast
  voxfuse_add_test(test_bundle_window SOURCES test_bundle_window.cpp DEPS voxfuse::stereo_mapping voxfuse::core)
  target_include_directories(test_bundle_window PRIVATE ${PROJECT_SOURCE_DIR}/stereo/mapping)
  # FeatureOdometry on synthetic pairs (tracked, lost, refused settings), fast
  voxfuse_add_test(test_feature_odometry SOURCES test_feature_odometry.cpp
    DEPS voxfuse::stereo_mapping voxfuse::stereo voxfuse::io voxfuse::core)
  # pipelines from files: the shipped pipelines/*.yaml, refused files, the motion model, and two files against
  # their odometry classes on 4 KITTI frames (~10 s idle in Release)
  voxfuse_add_test(test_pipeline SOURCES test_pipeline.cpp
    DEPS voxfuse::stereo_mapping voxfuse::stereo voxfuse::io voxfuse::core)
  target_compile_definitions(test_pipeline PRIVATE VOXFUSE_PIPELINES="${PROJECT_SOURCE_DIR}/pipelines")
  # slow: the keypoint pipelines over both 20-frame KITTI clips (~35 s idle in Release)
  voxfuse_add_test(test_keypoint_odometry SOURCES test_keypoint_odometry.cpp
    DEPS voxfuse::stereo_mapping voxfuse::stereo voxfuse::io voxfuse::core LABELS slow)
endif()
if(TARGET voxfuse)
  voxfuse_add_test(test_cli_disparity SOURCES test_cli_disparity.cpp
    DEPS voxfuse::stereo voxfuse::io voxfuse::core opencv_imgcodecs opencv_core)
  target_include_directories(test_cli_disparity PRIVATE ${PROJECT_SOURCE_DIR}/test/cli)
  target_compile_definitions(test_cli_disparity PRIVATE VOXFUSE_CLI="$<TARGET_FILE:voxfuse>")
  add_dependencies(test_cli_disparity voxfuse)
endif()
if(TARGET voxfuse AND TARGET voxfuse_stereo_mapping)
  voxfuse_add_test(test_cli_stereo SOURCES test_cli_stereo.cpp DEPS voxfuse::stereo voxfuse::io voxfuse::core
    LABELS slow)
  target_include_directories(test_cli_stereo PRIVATE ${PROJECT_SOURCE_DIR}/test/cli)
  target_compile_definitions(test_cli_stereo PRIVATE VOXFUSE_CLI="$<TARGET_FILE:voxfuse>")
  add_dependencies(test_cli_stereo voxfuse)
endif()
if(TARGET voxfuse AND TARGET voxfuse_stereo_mapping)
  # voxfuse run FILE against voxfuse stereo --pipeline NAME on 4 KITTI frames, and refused files (~8 s idle)
  voxfuse_add_test(test_cli_run SOURCES test_cli_run.cpp DEPS voxfuse::stereo voxfuse::io voxfuse::core)
  target_include_directories(test_cli_run PRIVATE ${PROJECT_SOURCE_DIR}/test/cli)
  target_compile_definitions(test_cli_run PRIVATE VOXFUSE_CLI="$<TARGET_FILE:voxfuse>"
    VOXFUSE_PIPELINES="${PROJECT_SOURCE_DIR}/pipelines")
  add_dependencies(test_cli_run voxfuse)
  # slow: three whole clips (20 + 20 + 25 pairs, ~10-20 s each idle in Release) through voxfuse stereo
  voxfuse_add_test(test_cli_feature_odometry SOURCES test_cli_feature_odometry.cpp
    DEPS voxfuse::stereo voxfuse::io voxfuse::core LABELS slow)
  target_include_directories(test_cli_feature_odometry PRIVATE ${PROJECT_SOURCE_DIR}/test/cli)
  target_compile_definitions(test_cli_feature_odometry PRIVATE VOXFUSE_CLI="$<TARGET_FILE:voxfuse>")
  add_dependencies(test_cli_feature_odometry voxfuse)
endif()
