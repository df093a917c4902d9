// Point-to-SDF registration: align points to the zero level set of a TSDF volume (the "SDF tracker").
#pragma once

#include <voxfuse/core/volume.hpp>
#include <voxfuse/registration/result.hpp>
#include <voxfuse/registration/robust_kernel.hpp>

#include <vector>

namespace voxfuse {

struct SdfRegistrationConfig {
  int max_iterations = 20;                              ///< Gauss-Newton steps per coarse-to-fine level
  RobustKernel kernel{RobustKernelType::kHuber, 0.01};  ///< on the SDF residual [m]
  float min_weight = 1.0f;  ///< every one of the 8 voxels around a sample must have at least this weight
  /// Use a point only while |sdf| at its transformed position is below this [m]; 0 = 0.95 * truncation
  /// (values at the truncation are clamped and carry no gradient).
  double max_abs_sdf_m = 0.0;
  /// Point strides of the coarse-to-fine levels, coarsest first; the last should be 1.
  std::vector<int> subsampling_levels = {4, 2, 1};
  double translation_eps_m = 1e-4;  ///< a level converges once an update moves less than this [m]
  double rotation_eps_rad = 1e-4;   ///< and rotates less than this [rad]
  int num_threads = 0;              ///< 0 = OpenMP default; results are identical for any count
};

/// Finds T_world_source minimising sum rho(sdf(T p)) over `points_source`, starting from T_world_source_init.
/// The result's T_target_source is T_world_source; score is the mean |sdf| of the used points [m].
/// When no point lands in the observed band, returns the initial pose with points_used = 0, converged = false.
/// @throw voxfuse::Error on an invalid config (non-positive iterations or strides, negative scales).
RegistrationResult RegisterToSdf(const Volume& volume, const std::vector<Eigen::Vector3d>& points_source,
                                 const Pose& T_world_source_init, const SdfRegistrationConfig& config = {});

}  // namespace voxfuse
