voxfuse_add_test(test_io
  SOURCES test_atomic_file.cpp test_vdb_io.cpp test_image_io.cpp test_mesh_io.cpp test_trajectory_io.cpp
          test_depth_log.cpp test_point_cloud_io.cpp test_kitti.cpp
          test_las.cpp test_imu_csv.cpp
  DEPS voxfuse::io voxfuse::core opencv_imgcodecs opencv_core)
# DEM files (GeoTIFF, 16-bit PNG, hillshade, map files) from maps that fusion builds.
if(TARGET voxfuse::fusion)
  voxfuse_add_test(test_dem_io SOURCES test_dem_io.cpp test_las_dem.cpp DEPS voxfuse::fusion voxfuse::io)
endif()
# LAZ decoding against the uncompressed twins in ../shared/data/laz_las_pairs.
voxfuse_add_test(test_laz SOURCES test_laz.cpp DEPS voxfuse::io voxfuse::core)
# The structural checks and CRC seal of .vdb files (private io header), and the fuzzers' regression inputs.
voxfuse_add_test(test_vdb_check SOURCES test_vdb_check.cpp DEPS voxfuse::io voxfuse::core)
target_include_directories(test_vdb_check PRIVATE ${PROJECT_SOURCE_DIR}/io/src)
# Also the stereo module's calibration readers (fuzz_euroc_calib, fuzz_kitti_calib).
voxfuse_add_test(test_fuzz_regressions SOURCES test_fuzz_regressions.cpp DEPS voxfuse::stereo voxfuse::io voxfuse::core)
target_compile_definitions(test_fuzz_regressions PRIVATE
  VOXFUSE_FUZZ_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions")
# Crash-safe saves: children saving in a loop are SIGKILLed at random moments; every target must read back whole.
# 200 kills for maps and 30 for each other writer take 30-55 s (slow); the short variant (20 and 3) runs in the
# sanitizer pass.
if(TARGET voxfuse::fusion)
  voxfuse_add_test(test_crash_safe_save SOURCES test_crash_safe_save.cpp DEPS voxfuse::io voxfuse::fusion voxfuse::core
    LABELS slow)
  if(TARGET voxfuse::stereo)
    target_link_libraries(test_crash_safe_save PRIVATE voxfuse::stereo)
    target_compile_definitions(test_crash_safe_save PRIVATE VOXFUSE_HAVE_STEREO=1)
  endif()
  add_test(NAME test_crash_safe_save_short COMMAND test_crash_safe_save WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_crash_safe_save_short PROPERTIES LABELS fast ENVIRONMENT "VOXFUSE_CRASH_KILLS=20,3"
    TIMEOUT 600)
endif()
