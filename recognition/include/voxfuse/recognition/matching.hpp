// Correspondences between model and scene keypoints by nearest neighbour in descriptor space.
#pragma once

#include <cstddef>
#include <vector>

namespace voxfuse::recognition {

/// A read-only view of `count` descriptors of `dim` floats each, stored contiguously row by row.
/// A descriptor whose first value is not finite counts as invalid (the SHOT convention for keypoints
/// without enough neighbours) and never matches.
struct DescriptorView {
  const float* data = nullptr;
  size_t count = 0;
  size_t dim = 0;

  const float* Row(size_t i) const { return data + i * dim; }
};

/// One model keypoint matched to one scene keypoint.
struct Correspondence {
  size_t model_index = 0;         ///< index into the model keypoints / descriptors
  size_t scene_index = 0;         ///< index into the scene keypoints / descriptors
  float squared_distance = 0.0f;  ///< squared descriptor distance (smaller = more similar)
};

struct MatchConfig {
  /// Accept a pair when its squared descriptor distance is below this. 0.25 is PCL's tutorial value for
  /// unit-norm SHOT (a distance of 0.5).
  float max_squared_distance = 0.25f;
  /// Keep up to this many nearest model descriptors per scene descriptor (each below the threshold), so a
  /// keypoint whose true counterpart is the 2nd or 3rd nearest still contributes it; grouping sorts them out.
  /// 1 = plain nearest neighbour (PCL's tutorial).
  int max_matches_per_scene = 1;
  int num_threads = 0;  ///< 0 = OpenMP default; 1 = serial reference path
};

/// For every valid scene descriptor, its nearest model descriptor (exact: blocked exhaustive search with the
/// dot products from a matrix product and an exact re-score of the near-minimal candidates, so the answer
/// equals brute force, ties to the lower model index); kept when closer than the threshold.
/// Result ordered by scene index, deterministic for any thread count.
/// @throw voxfuse::Error when the two views have different dimensions.
std::vector<Correspondence> MatchDescriptors(const DescriptorView& model, const DescriptorView& scene,
                                             const MatchConfig& config = {});

}  // namespace voxfuse::recognition
