// Real data: PCL's correspondence-grouping tutorial scene (Kinect) holds one milk carton.
#include <test_data.hpp>

#include <voxfuse/io/point_cloud_io.hpp>
#include <voxfuse/recognition/detect.hpp>
#include <voxfuse/recognition/part_model.hpp>

#include <gtest/gtest.h>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

// The tutorial's parameters: model / scene uniform sampling 1 cm / 3 cm, SHOT radius 2 cm, consensus 1 cm,
// at least 5 correspondences per group.
vr::DetectConfig MilkConfig() {
  vr::DetectConfig c;
  c.model_keypoints.uniform.voxel_size_m = 0.01;
  c.scene_keypoints.uniform.voxel_size_m = 0.03;
  c.normals.radius_m = 0.006;
  c.shot.support_radius_m = 0.02;
  c.grouping.consensus_epsilon_m = 0.01;
  c.grouping.min_group_size = 5;
  c.ransac.inlier_threshold_m = 0.01;
  c.verification.near_surface_m = 0.005;
  c.verification.max_score_m = 0.004;
  c.verification.min_surface_fraction = 0.5;
  return c;
}

}  // namespace

TEST(DetectReal, MilkCartonFoundOnceAndFitsWithinFiveMillimetres) {
  VOXFUSE_REQUIRE_DATA("pcl_object_recognition/milk_cartoon_all_small_clorox.pcd");
  const PointCloud scene =
      io::ReadPointCloud(test::DataPath("pcl_object_recognition/milk_cartoon_all_small_clorox.pcd"));
  const PointCloud model =
      vr::ModelFromCloud(io::ReadPointCloud(test::DataPath("pcl_object_recognition/milk.pcd")), MilkConfig().normals);
  const auto instances = vr::DetectPart(vr::DetectionScene::FromCloud(scene), model, MilkConfig()).instances;
  size_t verified = 0;
  for (const auto& inst : instances) verified += inst.verified;
  EXPECT_EQ(verified, 1u);  // one carton in the scene
  ASSERT_FALSE(instances.empty());
  // The bar: after refinement >= 80 % of the transformed model points within 5 mm of scene points.
  EXPECT_GE(instances.front().surface_fraction, 0.8);
  EXPECT_LE(instances.front().score, 0.004);
}
