# outliers: anomaly detection on sensor streams (IMU window features, standardisation, GMM / Mahalanobis / k-means
# detectors, fault injection for evaluation). Depends on core and Eigen only; files are read and written by callers.
file(GLOB outliers_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
voxfuse_add_library(outliers SOURCES ${outliers_sources} PUBLIC_DEPS voxfuse::core Eigen3::Eigen)
