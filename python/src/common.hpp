// Conversions between NumPy arrays and voxfuse's C++ values, shared by every binding file.
//
// Inputs: the C++ API takes owned containers (std::vector<Eigen::Vector3d>, Image<float>), so an array is copied
// once into one (a memcpy when it is C-contiguous float64 and the layouts agree). Outputs are never copied: the
// C++ container is moved to the heap and the returned array views it, owning it through a capsule.
#pragma once

#include <voxfuse/core/types.hpp>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace voxfuse::python {

namespace py = pybind11;

/// Shape of an array as "(480, 640)" for error messages.
std::string ShapeText(const py::array& a);
/// NumPy dtype name ("float64", "uint16", ...).
std::string DtypeText(const py::array& a);

/// An (N, 3) float64 or float32 array (any strides) as points. @throw TypeError / ValueError naming `name`.
std::vector<Eigen::Vector3d> PointsFromArray(const py::handle& obj, const char* name);
/// An (N, 3) float array as float colours (RGB in [0, 1]).
std::vector<Eigen::Vector3f> ColorsFromArray(const py::handle& obj, const char* name, size_t expected_rows);
/// A 4x4 rigid transform (rotation orthonormal within 1e-5, last row 0 0 0 1). None -> identity.
Pose PoseFromObject(const py::handle& obj, const char* name);
/// An (N, 4, 4) array of such transforms.
std::vector<Pose> PosesFromArray(const py::handle& obj, const char* name);
/// A 4x4 float64 array (copied: 128 bytes).
py::array_t<double> PoseToArray(const Pose& pose);
/// A 3-vector of finite floats.
Eigen::Vector3d Vector3FromObject(const py::handle& obj, const char* name);
/// A 2D float64 array (any strides, float32 accepted) as an Eigen matrix (rows x cols).
Eigen::MatrixXd MatrixFromArray(const py::handle& obj, const char* name, long expected_cols = -1);

/// Depth image: uint16 (value / depth_scale metres, exactly as the PNG reader) or float32 metres, shape (H, W).
DepthImage DepthFromArray(const py::handle& obj, double depth_scale, const char* name);
/// RGB image (H, W, 3) uint8.
RgbImage RgbFromArray(const py::handle& obj, const char* name);

/// Zero-copy view of a moved vector: the returned array owns the vector (through a capsule).
template <typename T>
py::array OwningArray(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* holder = new std::vector<T>(std::move(values));
  py::capsule owner(holder, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array(py::dtype::of<T>(), std::move(shape), holder->data(), owner);
}

/// Same for vectors of fixed-size Eigen vectors (packed: Vector3d is 3 doubles, no padding).
template <typename Scalar, int N>
py::array OwningArray(std::vector<Eigen::Matrix<Scalar, N, 1>>&& values) {
  static_assert(sizeof(Eigen::Matrix<Scalar, N, 1>) == N * sizeof(Scalar), "Eigen vectors must be packed");
  auto* holder = new std::vector<Eigen::Matrix<Scalar, N, 1>>(std::move(values));
  py::capsule owner(holder, [](void* p) { delete static_cast<std::vector<Eigen::Matrix<Scalar, N, 1>>*>(p); });
  const auto rows = static_cast<py::ssize_t>(holder->size());
  return py::array(py::dtype::of<Scalar>(), {rows, static_cast<py::ssize_t>(N)},
                   holder->empty() ? nullptr : holder->front().data(), owner);
}

/// A view (no copy) of a vector of Eigen vectors owned by `base` (a Python object that keeps it alive).
template <typename Scalar, int N>
py::array ViewArray(std::vector<Eigen::Matrix<Scalar, N, 1>>& values, const py::handle& base) {
  const auto rows = static_cast<py::ssize_t>(values.size());
  return py::array(py::dtype::of<Scalar>(), {rows, static_cast<py::ssize_t>(N)},
                   values.empty() ? nullptr : values.front().data(), base);
}

/// A depth image as an (H, W) float32 array without copying.
py::array DepthToArray(DepthImage&& depth);

/// The cloud of a Python argument: a voxfuse.PointCloud is used in place (no copy); an (N, 3) array is copied into
/// `storage`. @throw TypeError naming `name` otherwise.
const PointCloud& CloudFromObject(const py::handle& obj, PointCloud& storage, const char* name);

}  // namespace voxfuse::python
