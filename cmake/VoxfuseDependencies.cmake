# Every dependency is a Debian 12 package; scripts/install_deps.sh installs them.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# OpenMP is required: every parallel loop is an OpenMP pragma (voxfuse/core/parallel.hpp).
find_package(OpenMP REQUIRED)
find_package(TBB REQUIRED)
include(VoxfuseFindOpenVDB)
voxfuse_add_openvdb_module_path()
if(VOXFUSE_OPENVDB_ERROR)
  message(FATAL_ERROR "voxfuse: ${VOXFUSE_OPENVDB_ERROR}")
endif()
set(_voxfuse_shared_libs ${BUILD_SHARED_LIBS})
find_package(OpenVDB REQUIRED)
set(BUILD_SHARED_LIBS ${_voxfuse_shared_libs})  # FindOpenVDB.cmake sets it ON (for Boost) in our scope
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc calib3d features2d video)
# YAML files (EuRoC calibration, pipeline files).
find_package(yaml-cpp REQUIRED)
# Ceres: AdjustmentFromStereo's bundle adjustment (stereo/mapping/bundle_window.cpp, a private dependency of
# stereo_mapping). Found here, at the top level, so a static build's targets that link stereo_mapping see
# Ceres::ceres in every directory.
find_package(Ceres REQUIRED)

# PCL (test oracle and benchmark peer only) pulls in Debian's VTK, whose exported targets name MPI::MPI_C:
# find MPI (it needs the C language) here, at the top level, so find_package(PCL) works in any subdirectory.
if(VOXFUSE_BUILD_TESTS OR VOXFUSE_BUILD_BENCHMARKS)
  find_package(MPI QUIET COMPONENTS C)
endif()
