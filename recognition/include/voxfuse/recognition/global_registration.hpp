// Global (initialisation-free) registration of two clouds: keypoints + SHOT on both, descriptor matching,
// RANSAC over the correspondences, then point-to-plane ICP.
#pragma once

#include <voxfuse/core/normals.hpp>
#include <voxfuse/recognition/grouping.hpp>
#include <voxfuse/recognition/keypoints.hpp>
#include <voxfuse/recognition/matching.hpp>
#include <voxfuse/recognition/pose_estimation.hpp>
#include <voxfuse/recognition/shot.hpp>
#include <voxfuse/registration/icp.hpp>
#include <voxfuse/registration/result.hpp>

namespace voxfuse::recognition {

struct GlobalRegistrationConfig {
  /// Voxel-downsample both clouds first (one centroid per voxel) [m]; 0 = use them as they are. The
  /// keypoints, descriptors and ICP all run on the downsampled clouds.
  double voxel_m = 0.0;
  NormalEstimationConfig normals;  ///< PCA normals when a cloud has none (radius [m])
  KeypointConfig keypoints;        ///< same detector on both clouds
  ShotConfig shot;                 ///< support radius [m]
  MatchConfig match;               ///< nearest model descriptor per scene descriptor, squared distance below 0.25
  /// Keep only mutual nearest neighbours (the source descriptor's nearest target descriptor is the one whose
  /// nearest source descriptor it is): removes most outliers before RANSAC.
  bool mutual_filter = true;
  /// RANSAC over the largest geometric-consistency groups instead of over all correspondences.
  bool use_grouping = false;
  GroupingConfig grouping;
  /// RANSAC over the correspondences: 20000 triples, 1 cm inlier threshold, at least 3 inliers, threads from
  /// num_threads.
  RansacConfig ransac = [] {
    RansacConfig c;
    c.max_iterations = 20000;
    c.inlier_threshold_m = 0.01;
    c.min_inliers = 3;
    c.min_sample_distance_m = 0.0;
    c.early_stop_inlier_ratio = 1.0;
    c.seed = 0;
    c.num_threads = 0;
    return c;
  }();
  /// ICP after RANSAC; its correspondence distance should cover the RANSAC error (a few inlier thresholds).
  IcpPointToPlaneConfig icp = [] {
    IcpPointToPlaneConfig c;
    c.max_correspondence_distance_m = 0.05;
    c.final_correspondence_distance_m = 0.01;
    return c;
  }();
  bool refine = true;   ///< false: return the RANSAC pose (score = RANSAC inlier RMSE)
  int num_threads = 0;  ///< 0 = OpenMP default, passed to every stage; results do not depend on it
};

/// T_target_source aligning `source` onto `target` from any starting pose. The result's points_used, score
/// and rmse are ICP's (or RANSAC's inlier count and RMSE without refinement); converged = RANSAC succeeded
/// and ICP converged. When RANSAC finds no consistent triple the identity is returned with converged = false
/// and points_used = 0.
/// @throw voxfuse::Error on empty clouds or invalid configs.
RegistrationResult GlobalRegistration(const PointCloud& source, const PointCloud& target,
                                      const GlobalRegistrationConfig& config = {});

}  // namespace voxfuse::recognition

namespace voxfuse::recognition {

/// Settings scaled to a working resolution r [m] (the downsampling voxel): normals over 2.5 r, uniform keypoints
/// every 2.5 r, SHOT support 12 r, RANSAC inlier threshold 2 r, ICP from 5 r down to r.
/// @throw voxfuse::Error when resolution_m is not positive.
GlobalRegistrationConfig GlobalRegistrationConfigForResolution(double resolution_m);

}  // namespace voxfuse::recognition
