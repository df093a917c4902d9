// IntegrateDepth on an analytic wall (depth = 1 m everywhere): exact values, weighting, max weight,
// space carving, colour, empty-leaf pruning and input validation.
#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/integrate.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace voxfuse {
namespace {

constexpr double kVoxel = 0.02, kTrunc = 0.06;

PinholeCamera SmallCamera() { return {160, 120, 130.0, 130.0, 79.5, 59.5}; }
DepthImage Wall(double z) { return DepthImage(160, 120, static_cast<float>(z)); }

// Voxel on the optical axis at depth z: x = y = 0 projects onto the principal point, so sdf = wall - z.
float TsdfAt(const Volume& v, int k, float* weight = nullptr) {
  const openvdb::Coord c(0, 0, k);
  const auto voxel = v.GetVoxel(c);
  if (weight) *weight = voxel ? voxel->weight : 0.0f;
  return voxel ? voxel->sdf_m : NAN;
}

TEST(DepthBehaviour, BandValuesAndInactiveElsewhere) {
  Volume volume({kVoxel, kTrunc});
  const IntegrationStats stats = IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity());
  EXPECT_EQ(stats.points, 160u * 120u);
  EXPECT_EQ(stats.voxel_updates, volume.ActiveVoxelCount());  // one frame: one update per active voxel
  EXPECT_EQ(stats.leaves_touched, volume.LeafCount());
  EXPECT_NEAR(TsdfAt(volume, 48), 0.04, 1e-5);    // 4 cm in front of the wall (z = 0.96)
  EXPECT_NEAR(TsdfAt(volume, 50), 0.0, 1e-5);     // on the wall
  EXPECT_NEAR(TsdfAt(volume, 52), -0.04, 1e-5);   // 4 cm behind
  EXPECT_NEAR(TsdfAt(volume, 40), kTrunc, 1e-6);  // 20 cm in front, in a leaf the band reaches: free
  EXPECT_TRUE(std::isnan(TsdfAt(volume, 30)));    // 40 cm in front: no leaf of the band, not carved
  EXPECT_TRUE(std::isnan(TsdfAt(volume, 54)));    // 8 cm behind: occluded, never observed
  // No empty leaf is left behind.
  for (auto leaf = volume.grid().tree().cbeginLeaf(); leaf; ++leaf) EXPECT_FALSE(leaf->isEmpty());
  for (auto it = volume.grid().cbeginValueOn(); it; ++it) {
    ASSERT_EQ(VoxelCodec::Weight(*it), 1.0f);
    ASSERT_GE(volume.codec().Sdf(*it), -kTrunc - 1e-6);
  }
}

TEST(DepthBehaviour, LinearDropoffWeightsBehindTheSurface) {
  Volume volume({kVoxel, kTrunc});
  DepthIntegrationConfig config;
  config.weighting = Weighting::kLinearDropoff;
  IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), config);
  float w = 0;
  TsdfAt(volume, 48, &w);
  EXPECT_NEAR(w, 1.0, 1e-6);  // in front: full weight
  TsdfAt(volume, 52, &w);
  // 4 cm behind: 1 - 4/6, stored to the nearest weight step (VoxelCodec: 1/64).
  EXPECT_NEAR(w, 1.0 - 0.04 / kTrunc, 0.5 * VoxelCodec::kWeightStep + 1e-6);
}

TEST(DepthBehaviour, MaxWeightLetsNewObservationsWin) {
  Volume volume({kVoxel, kTrunc});
  DepthIntegrationConfig config;
  config.max_weight = 4.0f;
  for (int i = 0; i < 10; ++i) IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), config);
  float w = 0;
  EXPECT_NEAR(TsdfAt(volume, 50, &w), 0.0, 1e-6);
  EXPECT_EQ(w, 4.0f);
  // The wall moves 2 cm closer: the running average with the capped weight moves 1/5 of the way per frame.
  IntegrateDepth(volume, Wall(0.98), SmallCamera(), Pose::Identity(), config);
  EXPECT_NEAR(TsdfAt(volume, 50, &w), (0.0 * 4 - 0.02) / 5.0, 1e-6);
  EXPECT_EQ(w, 4.0f);
  for (int i = 0; i < 40; ++i) IntegrateDepth(volume, Wall(0.98), SmallCamera(), Pose::Identity(), config);
  EXPECT_NEAR(TsdfAt(volume, 50), -0.02, 1e-4);  // (4/5)^41 of the old value is left
}

TEST(DepthBehaviour, SpaceCarvingClearsFreeSpace) {
  Volume volume({kVoxel, kTrunc});
  DepthIntegrationConfig config;
  config.space_carving = true;
  config.min_depth_m = 0.3;
  IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), config);
  EXPECT_NEAR(TsdfAt(volume, 20), kTrunc, 1e-6);  // z = 0.4 m: free space, clamped to +truncation
  EXPECT_NEAR(TsdfAt(volume, 48), 0.04, 1e-5);
  EXPECT_TRUE(std::isnan(TsdfAt(volume, 10)));  // z = 0.2 m < min_depth: not observed
  // An object that moved away is erased by carving: a surface at 0.5 m, then the wall at 1 m many times.
  Volume moved({kVoxel, kTrunc});
  config.max_weight = 8.0f;
  IntegrateDepth(moved, Wall(0.5), SmallCamera(), Pose::Identity(), config);
  EXPECT_LT(TsdfAt(moved, 26), 0.0f);  // z = 0.52: behind the old surface
  for (int i = 0; i < 20; ++i) IntegrateDepth(moved, Wall(1.0), SmallCamera(), Pose::Identity(), config);
  EXPECT_GT(TsdfAt(moved, 26), 0.05f);  // now free space
}

TEST(DepthBehaviour, ColourIsAveraged) {
  Volume volume({kVoxel, kTrunc});
  RgbImage red(160, 120), blue(160, 120);
  for (size_t i = 0; i < red.data.size(); i += 3) red.data[i] = 255, blue.data[i + 2] = 255;
  IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), {}, &red);
  IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), {}, &blue);
  ASSERT_NE(volume.color(), nullptr);
  const openvdb::Vec3f c = volume.color()->getConstAccessor().getValue(openvdb::Coord(0, 0, 50));
  EXPECT_NEAR(c.x(), 0.5, 1e-6);
  EXPECT_NEAR(c.y(), 0.0, 1e-6);
  EXPECT_NEAR(c.z(), 0.5, 1e-6);
}

TEST(DepthBehaviour, InvalidDepthIsIgnored) {
  Volume volume({kVoxel, kTrunc});
  DepthImage depth = Wall(1.0);
  for (size_t i = 0; i < depth.data.size(); ++i)
    depth.data[i] = i % 3 == 0 ? NAN : (i % 3 == 1 ? std::numeric_limits<float>::infinity() : 0.0f);
  const IntegrationStats stats = IntegrateDepth(volume, depth, SmallCamera(), Pose::Identity());
  EXPECT_EQ(stats.points, 0u);
  EXPECT_TRUE(volume.empty());
  depth = Wall(9.0);  // beyond max_depth_m = 5
  EXPECT_EQ(IntegrateDepth(volume, depth, SmallCamera(), Pose::Identity()).points, 0u);
  EXPECT_TRUE(volume.empty());
}

TEST(DepthBehaviour, BadInputThrowsAndLeavesVolumeUntouched) {
  Volume volume({kVoxel, kTrunc});
  IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity());
  const size_t active = volume.ActiveVoxelCount();
  DepthIntegrationConfig bad_range;
  bad_range.min_depth_m = 2.0, bad_range.max_depth_m = 1.0;
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), bad_range), Error);
  DepthIntegrationConfig bad_weight;
  bad_weight.max_weight = 0.0f;
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), bad_weight), Error);
  EXPECT_THROW(IntegrateDepth(volume, DepthImage(640, 480, 1.0f), SmallCamera(), Pose::Identity()), Error);
  PinholeCamera bad_camera = SmallCamera();
  bad_camera.fx = 0.0;
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), bad_camera, Pose::Identity()), Error);
  Pose nan_pose = Pose::Identity();
  nan_pose.translation().x() = NAN;
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), nan_pose), Error);
  Pose far_pose = Pose::Identity();
  far_pose.translation().x() = 1e8;  // 5e9 voxels: beyond OpenVDB's 32-bit index range
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), far_pose), Error);
  DepthIntegrationConfig bad_box;
  bad_box.box_min_m = Eigen::Vector3d(0.0, 0.5, 0.0), bad_box.box_max_m = Eigen::Vector3d(1.0, 0.4, 1.0);
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), bad_box), Error);
  try {
    IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), bad_box);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("box_min_m <= box_max_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("on y"), std::string::npos) << e.what();
  }
  DepthIntegrationConfig nan_box;
  nan_box.box_max_m.z() = NAN;
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), nan_box), Error);
  RgbImage small_colour(10, 10);
  EXPECT_THROW(IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), {}, &small_colour), Error);
  EXPECT_EQ(volume.ActiveVoxelCount(), active);
  EXPECT_EQ(volume.color(), nullptr);
  try {
    IntegrateDepth(volume, Wall(1.0), SmallCamera(), Pose::Identity(), bad_range);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_depth_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace voxfuse
