voxfuse_add_test(test_io
  SOURCES atomic_file_test.cpp vdb_io_test.cpp image_io_test.cpp mesh_io_test.cpp trajectory_io_test.cpp
          depth_log_test.cpp point_cloud_io_test.cpp kitti_test.cpp
          las_test.cpp
  DEPS voxfuse::io voxfuse::core opencv_imgcodecs opencv_core)
