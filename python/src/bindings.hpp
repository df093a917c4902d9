// One Bind* function per topic (one source file each), called by module.cpp in dependency order.
#pragma once

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/types.hpp>

#include <pybind11/pybind11.h>

namespace voxfuse::python {

namespace py = pybind11;

void BindTypes(py::module_& m);         // types.cpp: PointCloud, PinholeCamera
void BindVolume(py::module_& m);        // volume.cpp: Volume, extract_mesh, raycast, save / load
void BindFusion(py::module_& m);        // fusion.cpp: integrate_depth, integrate_scan
void BindRegistration(py::module_& m);  // registration.cpp: register, register_to_sdf, downsampling
void BindRecognition(py::module_& m);   // recognition.cpp: detect_part, part models
void BindDem(py::module_& m);           // dem.cpp: ElevationMap, DEM rasters and files
void BindIo(py::module_& m);            // io.cpp: log, cloud, mesh, trajectory, LAS/LAZ, IMU readers and writers
void BindOutliers(py::module_& m);      // outliers.cpp: IMU outlier detectors

/// Camera from a 3x3 K (array-like) of an image of width x height, or a PinholeCamera (its size replaced by
/// width / height when those are > 0). @throw ValueError on skew or a non-positive focal length.
PinholeCamera CameraFromK(const py::handle& K, int width, int height);

}  // namespace voxfuse::python
