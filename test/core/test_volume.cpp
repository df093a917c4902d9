#include "analytic_volume.hpp"

#include <voxfuse/core/error.hpp>

#include <gtest/gtest.h>

#include <limits>

namespace voxfuse {
namespace {

TEST(Volume, RejectsAbsurdConfig) {
  EXPECT_THROW(Volume(VolumeConfig{0.0, 0.1, "m"}), Error);
  EXPECT_THROW(Volume(VolumeConfig{-0.01, 0.1, "m"}), Error);
  EXPECT_THROW(Volume(VolumeConfig{0.01, 0.005, "m"}), Error);  // truncation below one voxel
  EXPECT_THROW(Volume(VolumeConfig{std::numeric_limits<double>::quiet_NaN(), 0.1, "m"}), Error);
  EXPECT_NO_THROW(Volume(VolumeConfig{0.01, 0.03, "m"}));
}

TEST(Volume, WorldIndexTransformsAreInverse) {
  Volume volume(VolumeConfig{0.05, 0.15, "m"});
  const Eigen::Vector3d p(1.23, -4.56, 7.89);
  EXPECT_LT((volume.IndexToWorld(volume.WorldToIndex(p)) - p).norm(), 1e-12);
  const openvdb::Coord c = volume.WorldToCoord(p);
  EXPECT_EQ(c, openvdb::Coord(25, -91, 158));  // round(p / 0.05)
}

TEST(Volume, OutOfRangeCoordinatesAreErrors) {
  Volume volume(VolumeConfig{0.01, 0.03, "m"});
  EXPECT_FALSE(volume.InIndexRange(Eigen::Vector3d(1e8, 0, 0)));  // 1e10 voxels > int32
  EXPECT_THROW(volume.WorldToCoord(Eigen::Vector3d(1e8, 0, 0)), Error);
  EXPECT_THROW(volume.WorldToCoord(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0)), Error);
  SdfSampler sampler(volume);
  EXPECT_FALSE(sampler.Sample(Eigen::Vector3d(1e12, 0, 0)).has_value());
}

TEST(Volume, BoundingBoxAndCountsFollowActiveVoxels) {
  Volume volume(VolumeConfig{0.02, 0.06, "m"});
  EXPECT_TRUE(volume.empty());
  EXPECT_TRUE(volume.BoundingBoxWorld().isEmpty());
  test::FillAnalytic(
      volume,
      [](const Eigen::Vector3d& p) {
        return test::SphereSdf(p, {0, 0, 0}, 0.3);
      },
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5)), 0.06);
  EXPECT_GT(volume.ActiveVoxelCount(), 1000u);
  const auto box = volume.BoundingBoxWorld();
  // The band reaches radius 0.36 m; the box edge is the outermost voxel plus half a voxel.
  EXPECT_NEAR(box.max().x(), 0.36, 0.021);
  EXPECT_NEAR(box.min().z(), -0.36, 0.021);
  EXPECT_GE(volume.MemoryBytes(), volume.ActiveVoxelCount() * 4);  // one packed 32-bit value per voxel at least
}

TEST(Volume, PruneBelowWeightForgetsWeakVoxels) {
  Volume volume(VolumeConfig{0.02, 0.06, "m"});
  test::FillAnalytic(
      volume,
      [](const Eigen::Vector3d& p) {
        return test::SphereSdf(p, {0, 0, 0}, 0.3);
      },
      Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5)), 0.06);
  // Give the upper half weight 5, keep the lower half at 1.
  size_t upper = 0;
  const VoxelCodec& codec = volume.codec();
  for (auto it = volume.grid().beginValueOn(); it; ++it)
    if (it.getCoord().z() > 0) {
      it.setValue(codec.Pack(codec.Sdf(*it), 5.0f));
      ++upper;
    }
  volume.PruneBelowWeight(2.0f);
  EXPECT_EQ(volume.ActiveVoxelCount(), upper);
  for (auto it = volume.grid().cbeginValueOn(); it; ++it) {
    EXPECT_GT(it.getCoord().z(), 0);
    EXPECT_EQ(VoxelCodec::Weight(*it), 5.0f);
  }
}

}  // namespace
}  // namespace voxfuse
