voxfuse_add_test(test_outliers
  SOURCES test_window_features.cpp test_gmm.cpp test_mahalanobis.cpp test_kmeans.cpp test_detector.cpp
          test_fault_injection.cpp
  DEPS voxfuse::outliers)
# The evaluation on the real EuRoC log (a few seconds in Release).
voxfuse_add_test(test_outliers_euroc SOURCES test_outliers_euroc.cpp DEPS voxfuse::outliers voxfuse::io)
