"""voxfuse: sparse volumetric mapping on OpenVDB, from Python.

The C++ engine does the work (the GIL is released during long calls); arrays go in and out as NumPy arrays.
Inputs are copied once into the C++ containers (a memcpy for C-contiguous float64 points); results are returned
without copying (the arrays own the C++ buffers). C++ errors raise voxfuse.Error (a RuntimeError) with the C++
message, which names the file or parameter; wrong dtypes raise TypeError, wrong shapes ValueError.
"""

from ._voxfuse import *  # noqa: F401,F403
from ._voxfuse import Error, ElevationMap, __version__  # noqa: F401


def elevation_map_from_points(points, cell_size, origin=None, T_world_sensor=None, **integrate_options):
    """An ElevationMap of cell_size [m] with `points` (N, 3 float64 or a PointCloud) fused into it.

    origin: local origin in world coordinates (default: the first point snapped to the cell size);
    integrate_options: as ElevationMap.integrate (noise_a, noise_b, gate_mahalanobis, ...).
    """
    dem = ElevationMap(cell_size, origin)
    dem.integrate(points, T_world_sensor, **integrate_options)
    return dem


def elevation_map_from_las(path, cell_size, classification=None, **integrate_options):
    """The DEM of a LAS/LAZ file as `voxfuse dem --las` builds it: origin at the file's local origin (whole
    units), points fused in float64 relative to it; classification keeps one ASPRS class (2 = ground)."""
    import numpy as np

    las = read_las(path)  # noqa: F405
    points = las.points
    if classification is not None:
        points = points[las.classification == classification]
    dem = ElevationMap(cell_size, np.floor(las.origin), _las_units(las.header))
    T = np.eye(4)
    T[:3, 3] = las.origin
    dem.integrate(np.ascontiguousarray(points), T, **integrate_options)
    return dem


def _las_units(header):
    unit = header.get("horizontal_unit")
    if unit is None:
        return "m"
    metres = unit[1]
    if abs(metres - 1200.0 / 3937.0) < 1e-9:
        return "us-ft"
    if abs(metres - 0.3048) < 1e-9:
        return "ft"
    if abs(metres - 1.0) < 1e-9:
        return "m"
    raise Error(f"LAS horizontal unit '{unit[0]}' is not m, ft or us-ft")
