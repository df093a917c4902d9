// Correspondences between model and scene keypoints by nearest neighbour in descriptor space.
#pragma once

#include <cstddef>
#include <memory>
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

/// Exact nearest-neighbour search over high-dimensional float descriptors: a k-d tree split at the median
/// of the widest dimension, searched with the incremental bounds distance of Arya & Mount, so the answer
/// equals brute force (ties broken by the lower index). Immutable after construction; Nearest() is
/// thread-safe. Copies the descriptors it is built from.
class DescriptorKdTree {
 public:
  /// @throw voxfuse::Error when dim is 0 or data is null while count > 0.
  explicit DescriptorKdTree(const DescriptorView& descriptors, size_t leaf_size = 12);
  ~DescriptorKdTree();
  DescriptorKdTree(DescriptorKdTree&&) noexcept;
  DescriptorKdTree& operator=(DescriptorKdTree&&) noexcept;

  struct Neighbour {
    size_t index = 0;                  ///< row in the descriptors the tree was built from
    float squared_distance = 0.0f;     ///< squared Euclidean distance; +inf when the tree is empty
  };
  /// Nearest valid descriptor to `query` (dim floats). Returns squared_distance = +inf for an empty tree.
  Neighbour Nearest(const float* query) const;
  size_t size() const;
  size_t dim() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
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
/// dot products from a matrix product and an exact re-score of the near-minimal candidates; the same answer
/// as DescriptorKdTree, which prunes poorly in 352 dimensions); kept when closer than the threshold.
/// Result ordered by scene index, deterministic for any thread count.
/// @throw voxfuse::Error when the two views have different dimensions.
std::vector<Correspondence> MatchDescriptors(const DescriptorView& model, const DescriptorView& scene,
                                             const MatchConfig& config = {});

}  // namespace voxfuse::recognition
