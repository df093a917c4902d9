// ROI cropping (the KdTree and normals tests live in test/core).
#include "voxfuse/core/error.hpp"
#include "voxfuse/recognition/roi.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace voxfuse {
namespace {

TEST(Roi, BoxesKeepExactlyTheInsidePointsWithAttributes) {
  PointCloud cloud;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      cloud.points.emplace_back(i * 0.1, j * 0.1, 0.0);
      cloud.normals.emplace_back(0, 0, 1);
      cloud.colors.emplace_back(i / 10.f, j / 10.f, 0.f);
    }
  cloud.points.emplace_back(NAN, 0, 0);
  cloud.normals.emplace_back(0, 0, 1);
  cloud.colors.emplace_back(0, 0, 0);

  const auto aabb = recognition::CropToBox(cloud, recognition::AxisAlignedBox{{0.15, 0.25, -1}, {0.45, 0.55, 1}});
  EXPECT_EQ(aabb.indices.size(), 3u * 3u);  // x in {0.2, 0.3, 0.4}, y in {0.3, 0.4, 0.5}
  ASSERT_EQ(aabb.cloud.normals.size(), aabb.indices.size());
  ASSERT_EQ(aabb.cloud.colors.size(), aabb.indices.size());
  for (size_t k = 0; k < aabb.indices.size(); ++k) {
    EXPECT_EQ(aabb.cloud.points[k], cloud.points[aabb.indices[k]]);
    EXPECT_EQ(aabb.cloud.colors[k], cloud.colors[aabb.indices[k]]);
  }

  // Oriented box rotated 45 degrees about z at (0.5, 0.5): a diamond with half-diagonal 0.15 * sqrt(2) ~ 0.21.
  recognition::OrientedBox obox;
  obox.T_cloud_box = Pose(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()));
  obox.T_cloud_box.translation() = Eigen::Vector3d(0.5, 0.5, 0);
  obox.half_extents_m = Eigen::Vector3d(0.15, 0.15, 0.1);
  const auto ob = recognition::CropToBox(cloud, obox);
  for (size_t i = 0; i + 1 < cloud.size(); ++i) {
    const Eigen::Vector3d d = cloud.points[i] - Eigen::Vector3d(0.5, 0.5, 0);
    const bool inside = std::abs(d.x() + d.y()) / std::sqrt(2.0) <= 0.15 + 1e-12 &&
                        std::abs(d.x() - d.y()) / std::sqrt(2.0) <= 0.15 + 1e-12;
    const bool kept = std::count(ob.indices.begin(), ob.indices.end(), static_cast<int>(i)) > 0;
    // Points exactly on the boundary may go either way by rounding; strictly inside/outside must agree.
    if (std::abs(std::abs(d.x()) + std::abs(d.y()) - 0.15 * std::sqrt(2.0)) > 1e-9) {
      EXPECT_EQ(kept, inside) << i;
    }
  }

  // Centroid (0.45, 0.45, 0) + offsets: x, y in [0.3, 0.6].
  const auto rel =
      recognition::CropToRoi(cloud, recognition::CentroidRelativeBox{{-0.151, -0.151, -1}, {0.151, 0.151, 1}});
  EXPECT_EQ(rel.indices.size(), 4u * 4u);
  EXPECT_THROW(recognition::CropToBox(cloud, recognition::AxisAlignedBox{{1, 0, 0}, {0, 1, 1}}), Error);
}

}  // namespace
}  // namespace voxfuse
