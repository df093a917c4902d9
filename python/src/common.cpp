// NumPy <-> C++ conversions (see common.hpp for the copy policy).
#include "common.hpp"

#include <cmath>
#include <cstring>
#include <sstream>

namespace voxfuse::python {

std::string ShapeText(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s << (d ? ", " : "") << a.shape(d);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

std::string DtypeText(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

namespace {

py::array AsArray(const py::handle& obj, const char* name) {
  if (obj.is_none()) throw py::type_error(std::string(name) + " must be an array, got None");
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(std::string(name) + " must be an array");
  return a;
}

bool IsFloat64(const py::array& a) { return a.dtype().is(py::dtype::of<double>()); }
bool IsFloat32(const py::array& a) { return a.dtype().is(py::dtype::of<float>()); }

/// Reads element (r, c) of a 2D float32/float64 array with any strides.
template <typename T>
double At2(const py::array& a, py::ssize_t r, py::ssize_t c) {
  const char* p = static_cast<const char*>(a.data()) + r * a.strides(0) + c * a.strides(1);
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<double>(v);
}

py::array FloatMatrix(const py::handle& obj, const char* name, long cols) {
  py::array a = AsArray(obj, name);
  if (!IsFloat64(a) && !IsFloat32(a))
    throw py::type_error(std::string(name) + " must be a float64 or float32 array, got dtype " + DtypeText(a));
  if (a.ndim() != 2 || (cols >= 0 && a.shape(1) != cols))
    throw py::value_error(std::string(name) + " must have shape (N, " + (cols >= 0 ? std::to_string(cols) : "M") +
                          "), got " + ShapeText(a));
  return a;
}

}  // namespace

std::vector<Eigen::Vector3d> PointsFromArray(const py::handle& obj, const char* name) {
  const py::array a = FloatMatrix(obj, name, 3);
  const auto n = a.shape(0);
  std::vector<Eigen::Vector3d> points(static_cast<size_t>(n));
  if (n == 0) return points;
  if (IsFloat64(a) && (a.flags() & py::array::c_style)) {
    std::memcpy(points.front().data(), a.data(), static_cast<size_t>(n) * 3 * sizeof(double));  // same layout
  } else {
    const bool f64 = IsFloat64(a);
    for (py::ssize_t i = 0; i < n; ++i)
      for (py::ssize_t c = 0; c < 3; ++c) points[i][c] = f64 ? At2<double>(a, i, c) : At2<float>(a, i, c);
  }
  return points;
}

std::vector<Eigen::Vector3f> ColorsFromArray(const py::handle& obj, const char* name, size_t expected_rows) {
  const py::array a = FloatMatrix(obj, name, 3);
  if (static_cast<size_t>(a.shape(0)) != expected_rows)
    throw py::value_error(std::string(name) + " must have one row per point (" + std::to_string(expected_rows) +
                          "), got " + ShapeText(a));
  std::vector<Eigen::Vector3f> colors(expected_rows);
  const bool f64 = IsFloat64(a);
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t c = 0; c < 3; ++c)
      colors[i][c] = static_cast<float>(f64 ? At2<double>(a, i, c) : At2<float>(a, i, c));
  return colors;
}

Eigen::MatrixXd MatrixFromArray(const py::handle& obj, const char* name, long expected_cols) {
  const py::array a = FloatMatrix(obj, name, expected_cols);
  Eigen::MatrixXd m(a.shape(0), a.shape(1));
  const bool f64 = IsFloat64(a);
  for (py::ssize_t r = 0; r < a.shape(0); ++r)
    for (py::ssize_t c = 0; c < a.shape(1); ++c) m(r, c) = f64 ? At2<double>(a, r, c) : At2<float>(a, r, c);
  return m;
}

Pose PoseFromObject(const py::handle& obj, const char* name) {
  if (obj.is_none()) return Pose::Identity();
  // Poses are tiny: any real dtype is converted (documented in the stub).
  const auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + " must be a 4x4 matrix" +
                          (a ? ", got shape " + ShapeText(a) : std::string()));
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = a.at(r, c);
  if (!m.allFinite()) throw py::value_error(std::string(name) + " has a non-finite entry");
  if (m(3, 0) != 0 || m(3, 1) != 0 || m(3, 2) != 0 || m(3, 3) != 1)
    throw py::value_error(std::string(name) + " must have last row [0, 0, 0, 1]");
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  // 1e-5 admits poses printed with 6 significant digits; ReadPoseMatrix-style files are re-orthonormalised anyway.
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-5 || R.determinant() < 0)
    throw py::value_error(std::string(name) + " is not a rigid transform (its rotation is not orthonormal)");
  Pose pose = Pose::Identity();
  pose.matrix() = m;
  return pose;
}

std::vector<Pose> PosesFromArray(const py::handle& obj, const char* name) {
  const auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
    throw py::value_error(std::string(name) + " must have shape (N, 4, 4)");
  std::vector<Pose> poses;
  for (py::ssize_t i = 0; i < a.shape(0); ++i) poses.push_back(PoseFromObject(py::array(a[py::int_(i)]), name));
  return poses;
}

py::array_t<double> PoseToArray(const Pose& pose) {
  py::array_t<double> a({4, 4});
  auto w = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) w(r, c) = pose.matrix()(r, c);
  return a;
}

Eigen::Vector3d Vector3FromObject(const py::handle& obj, const char* name) {
  const auto a = py::array_t<double, py::array::forcecast>::ensure(obj);
  if (!a || a.size() != 3) throw py::value_error(std::string(name) + " must hold 3 numbers");
  Eigen::Vector3d v(a.data()[0], a.data()[1], a.data()[2]);
  if (!v.allFinite()) throw py::value_error(std::string(name) + " must be finite");
  return v;
}

DepthImage DepthFromArray(const py::handle& obj, double depth_scale, const char* name) {
  const py::array a = AsArray(obj, name);
  if (a.ndim() != 2) throw py::value_error(std::string(name) + " must have shape (H, W), got " + ShapeText(a));
  const bool u16 = a.dtype().is(py::dtype::of<std::uint16_t>());
  if (!u16 && !IsFloat32(a))
    throw py::type_error(std::string(name) + " must be uint16 (units of 1/depth_scale m) or float32 (metres), got " +
                         DtypeText(a) + " (convert with .astype(numpy.float32) if it holds metres)");
  if (u16 && !(depth_scale > 0.0 && std::isfinite(depth_scale)))
    throw py::value_error("depth_scale must be positive, got " + std::to_string(depth_scale));
  const auto h = a.shape(0), w = a.shape(1);
  DepthImage depth(static_cast<int>(w), static_cast<int>(h));
  const char* base = static_cast<const char*>(a.data());
  const double inv_scale = 1.0 / depth_scale;  // the PNG reader's arithmetic, so both paths agree bit for bit
  for (py::ssize_t v = 0; v < h; ++v)
    for (py::ssize_t u = 0; u < w; ++u) {
      const char* p = base + v * a.strides(0) + u * a.strides(1);
      float& out = depth.data[static_cast<size_t>(v) * w + u];
      if (u16) {
        std::uint16_t raw;
        std::memcpy(&raw, p, 2);
        out = static_cast<float>(raw * inv_scale);
      } else {
        std::memcpy(&out, p, 4);
      }
    }
  return depth;
}

RgbImage RgbFromArray(const py::handle& obj, const char* name) {
  const py::array a = AsArray(obj, name);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throw py::type_error(std::string(name) + " must be uint8, got " + DtypeText(a));
  if (a.ndim() != 3 || a.shape(2) != 3)
    throw py::value_error(std::string(name) + " must have shape (H, W, 3), got " + ShapeText(a));
  RgbImage rgb(static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)));
  const char* base = static_cast<const char*>(a.data());
  for (py::ssize_t v = 0; v < a.shape(0); ++v)
    for (py::ssize_t u = 0; u < a.shape(1); ++u)
      for (py::ssize_t c = 0; c < 3; ++c)
        rgb.At(static_cast<int>(u), static_cast<int>(v))[c] =
            static_cast<std::uint8_t>(base[v * a.strides(0) + u * a.strides(1) + c * a.strides(2)]);
  return rgb;
}

py::array DepthToArray(DepthImage&& depth) {
  const py::ssize_t h = depth.height, w = depth.width;
  return OwningArray(std::move(depth.data), {h, w});
}

const PointCloud& CloudFromObject(const py::handle& obj, PointCloud& storage, const char* name) {
  if (py::isinstance<PointCloud>(obj)) return obj.cast<const PointCloud&>();
  try {
    storage.points = PointsFromArray(obj, name);
  } catch (const py::type_error&) {
    throw py::type_error(std::string(name) + " must be a voxfuse.PointCloud or an (N, 3) float64/float32 array");
  }
  return storage;
}

}  // namespace voxfuse::python
