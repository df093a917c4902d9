// The voxfuse._voxfuse extension module; voxfuse/__init__.py re-exports it.
#include "bindings.hpp"

namespace voxfuse::python {

PYBIND11_MODULE(_voxfuse, m) {
  m.doc() = "voxfuse: sparse volumetric mapping on OpenVDB (C++ engine, NumPy in and out)";
  // voxfuse::Error carries the C++ message (it names the file or parameter); a RuntimeError subclass.
  py::register_exception<Error>(m, "Error", PyExc_RuntimeError);
  m.attr("__version__") = VOXFUSE_VERSION;
  BindTypes(m);
  BindVolume(m);
  BindFusion(m);
  BindRegistration(m);
  BindRecognition(m);
  BindDem(m);
  BindIo(m);
  BindOutliers(m);
}

}  // namespace voxfuse::python
