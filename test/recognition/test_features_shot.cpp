// SHOT descriptors against PCL 1.13's SHOTEstimationOMP on the real milk carton, plus invariance and determinism.
#include "pcl_cloud.hpp"
#include "test_data.hpp"
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/normals.hpp"
#include "voxfuse/recognition/keypoints.hpp"
#include "voxfuse/recognition/shot.hpp"

#include <pcl/features/shot_omp.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace voxfuse {
namespace {

constexpr const char* kMilk = "pcl_object_recognition/milk.pcd";

recognition::ShotConfig ShotWith(double support_radius_m, int threads) {
  recognition::ShotConfig c;
  c.support_radius_m = support_radius_m;
  c.num_threads = threads;
  return c;
}

struct Fixture {
  PointCloud cloud;
  std::vector<Eigen::Vector3d> keypoints;
};

// milk.pcd: ~13.7k points, ~2-3 mm spacing; normals in 1 cm, keypoints every 1 cm (the PCL tutorial's model_ss).
Fixture LoadMilk() {
  Fixture f;
  f.cloud = test::LoadPcd(test::DataPath(kMilk).string());
  NormalEstimationConfig normals;
  normals.radius_m = 0.01;
  EstimateNormals(f.cloud, normals);
  f.keypoints = recognition::Gather(f.cloud.points, recognition::UniformSampling(f.cloud, {0.01}));
  return f;
}

double Cosine(const recognition::ShotDescriptor& a, const recognition::ShotDescriptor& b) {
  double ab = 0, aa = 0, bb = 0;
  for (int i = 0; i < recognition::kShotSize; ++i) {
    ab += double(a[i]) * b[i];
    aa += double(a[i]) * a[i];
    bb += double(b[i]) * b[i];
  }
  return ab / std::sqrt(aa * bb);
}

TEST(Shot, MatchesPclShotEstimationOmpOnMilk) {
  VOXFUSE_REQUIRE_DATA(kMilk);
  const Fixture f = LoadMilk();
  ASSERT_GT(f.keypoints.size(), 100u);
  const double radius = 0.02;  // the tutorial's descr_rad
  const auto ours = recognition::ComputeShot(f.cloud, f.keypoints, ShotWith(radius, 2));

  pcl::SHOTEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::SHOT352> pcl_shot(2);
  pcl_shot.setRadiusSearch(radius);
  pcl_shot.setInputCloud(test::ToPclPoints(f.keypoints));
  pcl_shot.setSearchSurface(test::ToPclPoints(f.cloud.points));
  pcl_shot.setInputNormals(test::ToPclNormals(f.cloud.normals));
  pcl::PointCloud<pcl::SHOT352> theirs;
  pcl_shot.compute(theirs);
  ASSERT_EQ(theirs.size(), f.keypoints.size());

  double sum = 0, min_cos = 1;
  int compared = 0, valid_mismatch = 0, lrf_agree = 0;
  for (size_t k = 0; k < f.keypoints.size(); ++k) {
    const bool pcl_valid = std::isfinite(theirs[k].descriptor[0]);
    if (pcl_valid != ours.valid[k]) ++valid_mismatch;
    if (!pcl_valid || !ours.valid[k]) continue;
    recognition::ShotDescriptor d;
    std::copy(theirs[k].descriptor, theirs[k].descriptor + recognition::kShotSize, d.begin());
    const double c = Cosine(ours.descriptors[k], d);
    sum += c;
    min_cos = std::min(min_cos, c);
    ++compared;
    const Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>> rf(theirs[k].rf);
    if ((rf.cast<double>() - ours.lrfs[k]).cwiseAbs().maxCoeff() < 1e-3) ++lrf_agree;
  }
  const double mean = sum / compared;
  RecordProperty("keypoints_compared", compared);
  RecordProperty("mean_cosine", std::to_string(mean));
  RecordProperty("min_cosine", std::to_string(min_cos));
  RecordProperty("lrfs_agreeing", lrf_agree);
  EXPECT_EQ(valid_mismatch, 0);
  EXPECT_GT(compared, 100);
  EXPECT_GE(mean, 0.95);                    // the bar; float vs double rounding alone would give ~0.9999
  EXPECT_GE(lrf_agree, compared * 9 / 10);  // sign disambiguation ties may flip a few frames
}

TEST(Shot, RotationInvariantAndThreadCountIndependent) {
  VOXFUSE_REQUIRE_DATA(kMilk);
  const Fixture f = LoadMilk();
  const recognition::ShotConfig config = ShotWith(0.02, 1);
  const auto base = recognition::ComputeShot(f.cloud, f.keypoints, config);

  Pose T(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  T.translation() = Eigen::Vector3d(0.3, -0.2, 1.0);
  const PointCloud moved = Transformed(f.cloud, T);
  std::vector<Eigen::Vector3d> moved_kp;
  for (const auto& p : f.keypoints) moved_kp.push_back(T * p);
  const auto rotated = recognition::ComputeShot(moved, moved_kp, config);
  double sum = 0;
  int n = 0, frames_equal = 0;
  for (size_t k = 0; k < f.keypoints.size(); ++k) {
    if (!base.valid[k] || !rotated.valid[k]) continue;
    sum += Cosine(base.descriptors[k], rotated.descriptors[k]);
    ++n;
    if ((rotated.lrfs[k] * T.linear() - base.lrfs[k]).cwiseAbs().maxCoeff() < 1e-6) ++frames_equal;
  }
  RecordProperty("keypoints_compared", n);
  RecordProperty("mean_cosine", std::to_string(sum / n));
  RecordProperty("identical_lrfs", frames_equal);
  EXPECT_GT(sum / n, 0.99);  // only rounding differs; a rare tie in the LRF sign vote may flip one frame
  EXPECT_GE(frames_equal, n * 95 / 100);

  const auto two = recognition::ComputeShot(f.cloud, f.keypoints, ShotWith(0.02, 2));
  for (size_t k = 0; k < f.keypoints.size(); ++k) {
    ASSERT_EQ(base.valid[k], two.valid[k]);
    if (base.valid[k]) {
      ASSERT_EQ(base.descriptors[k], two.descriptors[k]);
    }
  }
}

TEST(Shot, SparseSupportIsInvalidAndBadInputThrows) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {0.001, 0, 0}, {0, 0.001, 0}};
  cloud.normals.assign(3, Eigen::Vector3d::UnitZ());
  const auto r = recognition::ComputeShot(cloud, {{0, 0, 0}, {1, 1, 1}}, ShotWith(0.02, 1));
  EXPECT_EQ(r.num_valid, 0);
  EXPECT_FALSE(r.valid[0]);
  EXPECT_TRUE(std::isnan(r.descriptors[0][0]));
  PointCloud no_normals;
  no_normals.points = cloud.points;
  EXPECT_THROW(recognition::ComputeShot(no_normals, {{0, 0, 0}}, {}), Error);
}

}  // namespace
}  // namespace voxfuse
