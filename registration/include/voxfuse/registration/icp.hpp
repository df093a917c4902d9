// Cloud-to-cloud ICP, point-to-point and point-to-plane, on the shared robust Gauss-Newton step.
#pragma once

#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/core/types.hpp>
#include <voxfuse/registration/result.hpp>
#include <voxfuse/registration/robust_kernel.hpp>

namespace voxfuse {

/// The residual IcpPointToPlane minimises for a correspondence (s, t), e = T s - t.
enum class PlaneObjective {
  kPointToPlane,  ///< n_t . e (Chen & Medioni)
  kSymmetric,     ///< (R n_s + n_t) . e, source normals too (Rusinkiewicz 2019)
  kPlaneToPlane,  ///< e^T (C_t + R C_s R^T)^-1 e with plane-regularised covariances (Segal et al. 2009, GICP)
};

struct IcpConfig {
  /// Correspondences farther apart than this are dropped [m]. ICP starts here and, each time it converges,
  /// halves the distance until final_correspondence_distance_m (coarse-to-fine in distance). A stage at distance
  /// d uses every clamp(floor(coarse_stride_per_relax d / final), 1, 8)-th source point and convergence thresholds scaled by d / final.
  double max_correspondence_distance_m = 0.5;
  double final_correspondence_distance_m = 0.0;  ///< 0 = same as max (a single stage) [m]
  int max_iterations = 50;                        ///< Gauss-Newton steps per stage
  /// Kernel on the point-to-point distance / point-to-plane residual; scale 0 = the stage's correspondence
  /// distance (Tukey then fades correspondences out smoothly towards the cut-off).
  RobustKernel kernel{RobustKernelType::kTukey, 0.0};
  double source_voxel_m = 0.0;     ///< voxel-downsample the source first (0 = use every point) [m]
  /// Ignore points of either cloud closer than this to its sensor (CropNearSensor; 0 = keep all) [m]. For
  /// vehicle-mounted lidars, whose own returns move with the sensor (KISS-ICP's min_range does the same).
  double min_range_m = 0.0;
  int normal_k_neighbors = 16;     ///< PCA neighbourhood for target normals when the target has none
  double translation_eps_m = 1e-5;  ///< a stage converges once an update moves less than this [m]
  double rotation_eps_rad = 1e-5;   ///< and rotates less than this [rad]
  int num_threads = 0;              ///< 0 = OpenMP default; results are identical for any count
  PlaneObjective plane_objective = PlaneObjective::kPointToPlane;  ///< IcpPointToPlane's residual
  /// kPlaneToPlane: covariance eigenvalue along the normal relative to the in-plane ones (GICP's epsilon).
  double plane_epsilon = 1e-3;
  /// Source stride of a stage at distance d: clamp(floor(coarse_stride_per_relax * d / final), 1, 8); 0.5 keeps
  /// every point down to twice the final distance, 1 thins the stage at twice the final distance too.
  double coarse_stride_per_relax = 0.5;
};

/// Minimises sum rho(|T s - t|) over nearest-neighbour pairs (s in source, t in target).
/// score = mean correspondence distance [m]; rmse over the same. Empty inputs return the initial pose with
/// points_used = 0. @throw voxfuse::Error on an invalid config.
RegistrationResult IcpPointToPoint(const PointCloud& source, const PointCloud& target,
                                   const Pose& T_target_source_init, const IcpConfig& config = {});

/// Minimises sum rho(n_t . (T s - t)) with target normals (used when present, else estimated by PCA and
/// oriented to target.T_cloud_sensor or the origin). score = mean |point-to-plane distance| [m].
/// @throw voxfuse::Error on an invalid config.
RegistrationResult IcpPointToPlane(const PointCloud& source, const PointCloud& target,
                                   const Pose& T_target_source_init, const IcpConfig& config = {});

/// Point-to-plane ICP (n_t . e) of `source` points, used as given, against a target with normals and a kd-tree
/// the caller built on exactly target.points, so that many calls against one target (e.g. every detection
/// hypothesis in a scene) build nothing. Same stages, kernel and convergence as above; source_voxel_m,
/// min_range_m and plane_objective do not apply. Target normals with squared norm < 0.5 are not used as planes.
/// @throw voxfuse::Error when the target has no normals or the config is invalid.
RegistrationResult IcpPointToPlane(const std::vector<Eigen::Vector3d>& source, const PointCloud& target,
                                   const KdTree& target_tree, const Pose& T_target_source_init,
                                   const IcpConfig& config = {});

}  // namespace voxfuse
