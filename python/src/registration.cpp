// Registration: ICP (point-to-point, point-to-plane), point-to-SDF, global (SHOT + RANSAC), cloud preparation.
#include "bindings.hpp"
#include "common.hpp"

#include <voxfuse/core/normals.hpp>
#include <voxfuse/recognition/global_registration.hpp>
#include <voxfuse/registration/cloud_prep.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/register_to_sdf.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>

#include <pybind11/stl.h>

namespace voxfuse::python {
namespace {

RobustKernelType ParseKernel(const std::string& name) {
  if (name == "none") return RobustKernelType::kNone;
  if (name == "huber") return RobustKernelType::kHuber;
  if (name == "tukey") return RobustKernelType::kTukey;
  throw py::value_error("kernel must be 'none', 'huber' or 'tukey', got '" + name + "'");
}

PlaneObjective ParseObjective(const std::string& name) {
  if (name == "point_to_plane") return PlaneObjective::kPointToPlane;
  if (name == "symmetric") return PlaneObjective::kSymmetric;
  if (name == "plane_to_plane") return PlaneObjective::kPlaneToPlane;
  throw py::value_error("plane_objective must be 'point_to_plane', 'symmetric' or 'plane_to_plane', got '" + name +
                        "'");
}

py::tuple Result(RegistrationResult&& r) {
  py::array T = PoseToArray(r.T_target_source);
  return py::make_tuple(T, py::cast(std::move(r)));
}

SdfRegistrationConfig SdfConfig(int max_iterations, const std::string& kernel, double kernel_scale, float min_weight,
                                double max_abs_sdf, const std::vector<int>& levels, double translation_eps,
                                double rotation_eps, int num_threads) {
  SdfRegistrationConfig c;
  c.max_iterations = max_iterations;
  c.kernel = {ParseKernel(kernel), kernel_scale};
  c.min_weight = min_weight;
  c.max_abs_sdf_m = max_abs_sdf;
  c.subsampling_levels = levels;
  c.translation_eps_m = translation_eps;
  c.rotation_eps_rad = rotation_eps;
  c.num_threads = num_threads;
  return c;
}

py::tuple Register(const py::handle& source_obj, const py::handle& target_obj, const std::string& method,
                   const py::handle& T_init_obj, double max_dist, double final_dist, int max_iterations,
                   double source_voxel, const std::optional<double>& target_voxel, double min_range,
                   double normal_radius, int normal_k, const std::string& plane_objective, double translation_eps,
                   double rotation_eps, const std::optional<std::string>& kernel,
                   const std::optional<double>& kernel_scale, double resolution, std::uint64_t seed, int num_threads) {
  PointCloud source_storage;
  const PointCloud& source = CloudFromObject(source_obj, source_storage, "source");
  const Pose T_init = PoseFromObject(T_init_obj, "T_init");
  if (method == "sdf") {
    if (!py::isinstance<Volume>(target_obj)) throw py::type_error("method 'sdf' needs a voxfuse.Volume as target");
    const Volume& volume = target_obj.cast<const Volume&>();
    // Huber at half a voxel, as `voxfuse register --method sdf`.
    const SdfRegistrationConfig c =
        SdfConfig(max_iterations, kernel.value_or("huber"), kernel_scale.value_or(0.5 * volume.voxel_size_m()), 1.0f,
                  0.0, {4, 2, 1}, 1e-4, 1e-4, num_threads);
    RegistrationResult r;
    {
      py::gil_scoped_release release;
      r = RegisterToSdf(volume, source.points, T_init, c);
    }
    return Result(std::move(r));
  }
  PointCloud target_storage;
  const PointCloud& target = CloudFromObject(target_obj, target_storage, "target");
  if (method == "global") {
    recognition::GlobalRegistrationConfig c = recognition::GlobalRegistrationConfigForResolution(resolution);
    c.ransac.seed = seed;
    c.num_threads = num_threads;
    RegistrationResult r;
    {
      py::gil_scoped_release release;
      r = recognition::GlobalRegistration(Transformed(source, T_init), target, c);
      r.T_target_source = r.T_target_source * T_init;
    }
    return Result(std::move(r));
  }
  if (method != "point" && method != "plane")
    throw py::value_error("method must be 'point', 'plane', 'sdf' or 'global', got '" + method + "'");
  IcpPointToPlaneConfig c;
  c.max_correspondence_distance_m = max_dist;
  c.final_correspondence_distance_m = final_dist;
  c.max_iterations = max_iterations;
  c.source_voxel_m = source_voxel;
  c.target_voxel_m = target_voxel.value_or(source_voxel);
  c.min_range_m = min_range;
  c.normal_radius_m = normal_radius;
  c.normal_k_neighbors = normal_k;
  c.plane_objective = ParseObjective(plane_objective);
  c.translation_eps_m = translation_eps;
  c.rotation_eps_rad = rotation_eps;
  c.kernel = {ParseKernel(kernel.value_or("tukey")), kernel_scale.value_or(0.0)};
  c.num_threads = num_threads;
  RegistrationResult r;
  {
    py::gil_scoped_release release;
    r = method == "plane" ? IcpPointToPlane(source, target, T_init, c)
                          : IcpPointToPoint(source, target, T_init, static_cast<const IcpPointToPointConfig&>(c));
  }
  return Result(std::move(r));
}

}  // namespace

void BindRegistration(py::module_& m) {
  py::class_<RegistrationResult>(m, "RegistrationInfo", "How a registration went (the pose is returned beside it).")
      .def_property_readonly(
          "T", [](const RegistrationResult& r) { return PoseToArray(r.T_target_source); },
          "the estimated 4x4 T_target_source (T_world_source for point-to-SDF)")
      .def_readonly("iterations", &RegistrationResult::iterations, "Gauss-Newton steps, all stages together")
      .def_readonly("converged", &RegistrationResult::converged)
      .def_readonly("points_used", &RegistrationResult::points_used, "points in the final linearisation")
      .def_readonly("score", &RegistrationResult::score, "mean |residual| of the used points [m]")
      .def_readonly("rmse", &RegistrationResult::rmse, "sqrt(mean residual^2) [m]")
      .def_property_readonly(
          "hessian",
          [](const RegistrationResult& r) {
            py::array_t<double> H({6, 6});
            auto w = H.mutable_unchecked<2>();
            for (int i = 0; i < 6; ++i)
              for (int j = 0; j < 6; ++j) w(i, j) = r.hessian(i, j);
            return H;
          },
          "final J^T W J over (translation, rotation) applied on the left, 6x6")
      .def_property_readonly(
          "seconds_by_stage",
          [](const RegistrationResult& r) {
            py::dict d;
            for (const auto& [name, s] : r.seconds_by_stage) d[py::str(name)] = s;
            return d;
          },
          "wall time of each part of the call [s]")
      .def("__repr__", [](const RegistrationResult& r) {
        return "RegistrationInfo(iterations=" + std::to_string(r.iterations) +
               ", converged=" + (r.converged ? "True" : "False") + ", points_used=" + std::to_string(r.points_used) +
               ", score=" + std::to_string(r.score) + ", rmse=" + std::to_string(r.rmse) + ")";
      });

  m.def("register", &Register, py::arg("source"), py::arg("target"), py::arg("method") = "plane",
        py::arg("T_init") = py::none(), py::arg("max_correspondence_distance") = 0.0,
        py::arg("final_correspondence_distance") = 0.0, py::arg("max_iterations") = 50, py::arg("source_voxel") = 0.0,
        py::arg("target_voxel") = py::none(), py::arg("min_range") = 0.0, py::arg("normal_radius") = 0.0,
        py::arg("normal_k") = 16, py::arg("plane_objective") = "point_to_plane", py::arg("translation_eps") = 1e-5,
        py::arg("rotation_eps") = 1e-5, py::arg("kernel") = py::none(), py::arg("kernel_scale") = py::none(),
        py::arg("resolution") = 0.01, py::arg("seed") = 0, py::arg("num_threads") = 0,
        "Estimates T_target_source, mapping source points into the target frame: returns (T (4, 4), "
        "RegistrationInfo).\n"
        "method: 'plane' (point-to-plane ICP; target normals used when present, else PCA), 'point' "
        "(point-to-point ICP), 'sdf' (point-to-SDF; target is a Volume; Huber at half a voxel unless kernel_scale), "
        "'global' (keypoints + SHOT + RANSAC then ICP, radii from `resolution` [m]; needs no T_init).\n"
        "kernel: 'none', 'huber' or 'tukey' (default tukey for ICP at the stage distance, huber for sdf). "
        "source / target: PointCloud or (N, 3) arrays. ICP distances 0 are derived from the clouds; "
        "target_voxel defaults to source_voxel. Same settings as `voxfuse register`.");
  m.def(
      "register_to_sdf",
      [](const Volume& volume, const py::handle& points, const py::handle& T_init, int max_iterations,
         const std::string& kernel, double kernel_scale, float min_weight, double max_abs_sdf,
         const std::vector<int>& levels, double translation_eps, double rotation_eps, int num_threads) {
        PointCloud storage;
        const PointCloud& cloud = CloudFromObject(points, storage, "points");
        const Pose T = PoseFromObject(T_init, "T_init");
        const SdfRegistrationConfig c = SdfConfig(max_iterations, kernel, kernel_scale, min_weight, max_abs_sdf, levels,
                                                  translation_eps, rotation_eps, num_threads);
        RegistrationResult r;
        {
          py::gil_scoped_release release;
          r = RegisterToSdf(volume, cloud.points, T, c);
        }
        return Result(std::move(r));
      },
      py::arg("volume"), py::arg("points"), py::arg("T_init") = py::none(), py::arg("max_iterations") = 20,
      py::arg("kernel") = "huber", py::arg("kernel_scale") = 0.01, py::arg("min_weight") = 1.0f,
      py::arg("max_abs_sdf") = 0.0, py::arg("levels") = std::vector<int>{4, 2, 1}, py::arg("translation_eps") = 1e-4,
      py::arg("rotation_eps") = 1e-4, py::arg("num_threads") = 0,
      "Aligns points (N, 3) to the zero level set of a Volume from T_init: (T_world_source (4, 4), "
      "RegistrationInfo). score = mean |sdf| of the used points [m].");

  m.def(
      "voxel_downsample",
      [](const py::handle& cloud_obj, double voxel, double min_range) {
        PointCloud storage;
        const PointCloud& cloud = CloudFromObject(cloud_obj, storage, "cloud");
        py::gil_scoped_release release;
        return VoxelDownsample(cloud, voxel, min_range);
      },
      py::arg("cloud"), py::arg("voxel"), py::arg("min_range") = 0.0,
      "One centroid per occupied voxel of edge `voxel` [m] (sorted by voxel key), after dropping points within "
      "min_range of the sensor: a new PointCloud.");
  m.def(
      "crop_near_sensor",
      [](const py::handle& cloud_obj, double min_range) {
        PointCloud storage;
        return CropNearSensor(CloudFromObject(cloud_obj, storage, "cloud"), min_range);
      },
      py::arg("cloud"), py::arg("min_range"), "The points at least min_range [m] from the cloud's sensor.");
  m.def(
      "estimate_normals",
      [](PointCloud& cloud, double radius, int max_neighbors, const py::handle& viewpoint, int num_threads) {
        NormalEstimationConfig c;
        c.radius_m = radius;
        c.max_neighbors = max_neighbors;
        c.num_threads = num_threads;
        std::optional<Eigen::Vector3d> vp;
        if (!viewpoint.is_none()) vp = Vector3FromObject(viewpoint, "viewpoint");
        NormalEstimationResult r;
        {
          py::gil_scoped_release release;
          r = EstimateNormals(cloud, c, vp);
        }
        const auto n = static_cast<py::ssize_t>(r.curvature.size());
        return OwningArray(std::move(r.curvature), {n});
      },
      py::arg("cloud"), py::arg("radius"), py::arg("max_neighbors") = 0, py::arg("viewpoint") = py::none(),
      py::arg("num_threads") = 0,
      "Sets cloud.normals in place by PCA over `radius` [m], oriented towards the viewpoint (default: the "
      "cloud's sensor, else the origin); returns the surface variation per point (NaN where invalid).");
  m.def(
      "evaluate_trajectory",
      [](const py::handle& estimated, const py::handle& ground_truth, int rpe_delta) {
        const TrajectoryErrors e = EvaluateTrajectory(PosesFromArray(estimated, "estimated"),
                                                      PosesFromArray(ground_truth, "ground_truth"), rpe_delta);
        py::dict d;
        d["pairs"] = e.pairs;
        d["T_gt_est"] = PoseToArray(e.T_gt_est);
        d["ate_rmse"] = e.ate_rmse_m;
        d["ate_mean"] = e.ate_mean_m;
        d["ate_max"] = e.ate_max_m;
        d["rpe_delta"] = e.rpe_delta;
        d["rpe_pairs"] = e.rpe_pairs;
        d["rpe_trans_rmse"] = e.rpe_trans_rmse_m;
        d["rpe_rot_rmse_deg"] = e.rpe_rot_rmse_deg;
        return d;
      },
      py::arg("estimated"), py::arg("ground_truth"), py::arg("rpe_delta") = 1,
      "ATE (after rigid alignment) and RPE of associated pose lists (N, 4, 4) as in the TUM benchmark: a dict "
      "[m, deg].");
}

}  // namespace voxfuse::python
