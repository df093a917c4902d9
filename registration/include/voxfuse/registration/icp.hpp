// Cloud-to-cloud ICP, point-to-point and point-to-plane, on the shared robust Gauss-Newton step.
#pragma once

#include <voxfuse/core/kdtree.hpp>
#include <voxfuse/core/types.hpp>
#include <voxfuse/registration/result.hpp>
#include <voxfuse/registration/robust_kernel.hpp>

#include <string>
#include <utility>
#include <vector>

namespace voxfuse {

/// The residual IcpPointToPlane minimises for a correspondence (s, t), e = T s - t.
enum class PlaneObjective {
  kPointToPlane,  ///< n_t . e (Chen & Medioni)
  kSymmetric,     ///< (R n_s + n_t) . e, source normals too (Rusinkiewicz 2019)
  kPlaneToPlane,  ///< e^T (C_t + R C_s R^T)^-1 e with plane-regularised covariances (Segal et al. 2009, GICP)
};

/// Stages, kernel and stopping rule of every ICP call. ICP starts at max_correspondence_distance_m and, each time
/// a stage converges, halves the distance down to final_correspondence_distance_m (coarse-to-fine in distance).
/// A stage at distance d uses every clamp(floor(coarse_stride_per_relax * d / final), 1, 8)-th source point and
/// convergence thresholds scaled by d / final.
struct IcpConfig {
  /// First correspondence distance [m], > 0: pairs farther apart are dropped. 0 = derive from the clouds
  /// (DeriveIcpDefaults; the cloud overloads do it themselves, the prebuilt-tree overload needs it set).
  double max_correspondence_distance_m = 0.0;
  /// Last correspondence distance [m], in (0, max]. 0 = derive from the clouds (as above).
  double final_correspondence_distance_m = 0.0;
  int max_iterations = 50;  ///< Gauss-Newton steps per stage, >= 1
  /// Kernel on the point-to-point distance / point-to-plane residual; scale 0 = the stage's correspondence
  /// distance (Tukey then fades correspondences out smoothly towards the cut-off).
  RobustKernel kernel{RobustKernelType::kTukey, 0.0};
  int num_threads = 0;              ///< 0 = OpenMP default; results are identical for any count
  double translation_eps_m = 1e-5;  ///< a stage converges once an update moves less than this [m], > 0
  double rotation_eps_rad = 1e-5;   ///< and rotates less than this [rad], > 0
  /// Source stride factor (> 0) of the coarse stages (formula above): 0.5 keeps every point down to twice the
  /// final distance, 1 thins the stage at twice the final distance too.
  double coarse_stride_per_relax = 0.5;
};

/// IcpPointToPoint's config: the stages plus the preparation of both clouds.
struct IcpPointToPointConfig : IcpConfig {
  double source_voxel_m = 0.0;  ///< voxel-downsample the source first [m], >= 0 (0 = use every point)
  /// Voxel-downsample the target first [m], >= 0 (0 = use every point); target planes then come from the
  /// downsampled cloud. For lidar scans 0.1 m on both clouds is what small_gicp / fast_gicp use.
  double target_voxel_m = 0.0;
  /// Ignore points of either cloud closer than this to its sensor (CropNearSensor; 0 = keep all) [m], >= 0. For
  /// vehicle-mounted lidars, whose own returns move with the sensor (KISS-ICP's min_range does the same).
  double min_range_m = 0.0;
};

/// IcpPointToPlane's config (clouds): also how the planes are found and which residual is used.
struct IcpPointToPlaneConfig : IcpPointToPointConfig {
  int normal_k_neighbors = 16;  ///< PCA neighbourhood (>= 3 points) for normals when a cloud has none
  /// Neighbours farther than this are left out of the PCA [m]; 0 = 4 x max_correspondence_distance_m.
  double normal_radius_m = 0.0;
  PlaneObjective plane_objective = PlaneObjective::kPointToPlane;
  /// kPlaneToPlane: covariance eigenvalue along the normal relative to the in-plane ones, in (0, 1] (GICP's
  /// epsilon).
  double plane_epsilon = 1e-3;
};

/// What DeriveIcpDefaults measured and filled in.
struct IcpDerivedDefaults {
  /// Sampling radius [m]: median distance from a point to its 8th nearest neighbour in its own cloud (the radius
  /// of a 9-point patch; unlike the nearest-neighbour distance it sees the gap between lidar rings), over an even
  /// sample of at most 2000 finite points per cloud; the larger of the two clouds.
  double sampling_radius_m = 0.0;
  /// Extent [m]: diagonal of the axis-aligned bounding box of the finite points; the smaller of the two clouds.
  double extent_m = 0.0;
  /// The fields that were 0 (unset) and the values given them, by field name, in a fixed order.
  std::vector<std::pair<std::string, double>> filled;
};

/// Fills the unset (0) scale-dependent fields of `config` from the clouds, with s = sampling radius and
/// x = extent (IcpDerivedDefaults):
///   final_correspondence_distance_m = s (a point of one scan lies within a patch radius of the other scan's
///     points on the same surface);
///   max_correspondence_distance_m   = clamp(min(x / 10, 20 s), final, inf) (coarse stages reach 20 patch
///     radii, at most a tenth of the object);
///   normal_radius_m (IcpPointToPlaneConfig only) = 4 x max_correspondence_distance_m.
/// The source voxel and min_range_m are not derived (0 = off). Fields already set are kept (a set max below the
/// derived final lowers the final to it). With fewer than 2 finite points in a cloud nothing is derived.
/// Rule measured on the Stanford bunny scans and a Velodyne pair: registration/README.md.
IcpDerivedDefaults DeriveIcpDefaults(const PointCloud& source, const PointCloud& target, IcpPointToPointConfig& config);
IcpDerivedDefaults DeriveIcpDefaults(const PointCloud& source, const PointCloud& target, IcpPointToPlaneConfig& config);

/// Minimises sum rho(|T s - t|) over nearest-neighbour pairs (s in source, t in target); unset distances are
/// derived first (DeriveIcpDefaults). score = mean correspondence distance [m]; rmse over the same. Empty
/// inputs return the initial pose with points_used = 0. @throw voxfuse::Error on an invalid config.
RegistrationResult IcpPointToPoint(const PointCloud& source, const PointCloud& target, const Pose& T_target_source_init,
                                   const IcpPointToPointConfig& config = {});

/// Minimises sum rho(r) with r the residual of config.plane_objective, target normals used when present, else
/// estimated by PCA (core PcaOfNeighbours) and oriented to target.T_cloud_sensor or the origin; points without
/// a plane are skipped. Unset distances are derived first (DeriveIcpDefaults). score = mean |point-to-plane
/// distance| [m]. @throw voxfuse::Error on an invalid config.
RegistrationResult IcpPointToPlane(const PointCloud& source, const PointCloud& target, const Pose& T_target_source_init,
                                   const IcpPointToPlaneConfig& config = {});

/// Point-to-plane ICP (n_t . e) of `source` points, used as given, against a target with normals and a kd-tree
/// the caller built on exactly target.points, so that many calls against one target (e.g. every detection
/// hypothesis in a scene) build nothing. Same stages, kernel and convergence as above; both correspondence
/// distances must be set (> 0). Target normals with squared norm < 0.5 (or NaN) are not used as planes.
/// @throw voxfuse::Error when the target has no normals or the config is invalid.
RegistrationResult IcpPointToPlane(const std::vector<Eigen::Vector3d>& source, const PointCloud& target,
                                   const KdTree& target_tree, const Pose& T_target_source_init,
                                   const IcpConfig& config);

}  // namespace voxfuse
