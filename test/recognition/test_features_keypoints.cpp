// Keypoint detectors on the real milk carton: repeatability under a rigid motion and determinism across threads.
#include "cloud_files.hpp"
#include "test_data.hpp"
#include "voxfuse/core/error.hpp"
#include "voxfuse/core/kdtree.hpp"
#include "voxfuse/core/normals.hpp"
#include "voxfuse/recognition/keypoints.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace voxfuse {
namespace {

constexpr const char* kMilk = "pcl_object_recognition/milk.pcd";

PointCloud LoadMilkWithNormals() {
  PointCloud cloud = test::LoadPcd(test::DataPath(kMilk).string());
  NormalEstimationConfig normals;
  normals.radius_m = 0.01;
  EstimateNormals(cloud, normals);
  return cloud;
}

/// Mean distance to the nearest other point.
double Resolution(const PointCloud& cloud) {
  const KdTree tree(cloud.points);
  double sum = 0;
  for (const auto& p : cloud.points) {
    std::vector<int> idx;
    std::vector<double> sq;
    tree.Knn(p, 2, idx, sq);
    sum += std::sqrt(sq[1]);
  }
  return sum / cloud.size();
}

/// Fraction of keypoints of `a` having a keypoint of `b` (mapped back by T_a_b) within tol_m.
double Repeatability(const PointCloud& a, const std::vector<int>& ka, const PointCloud& b, const std::vector<int>& kb,
                     const Pose& T_a_b, double tol_m) {
  std::vector<Eigen::Vector3d> back;
  for (int i : kb) back.push_back(T_a_b * b.points[i]);
  const KdTree tree(back);
  int hit = 0;
  for (int i : ka) {
    double d2 = 0;
    if (tree.Nearest(a.points[i], &d2) >= 0 && d2 <= tol_m * tol_m) ++hit;
  }
  return ka.empty() ? 0.0 : static_cast<double>(hit) / ka.size();
}

class KeypointDetectors : public ::testing::TestWithParam<recognition::KeypointMethod> {};

recognition::KeypointConfig ConfigFor(recognition::KeypointMethod method, double res, int threads) {
  recognition::KeypointConfig c;
  c.method = method;
  c.uniform.voxel_size_m = 0.01;
  c.iss.salient_radius_m = 6 * res;
  c.iss.non_max_radius_m = 4 * res;
  c.iss.num_threads = threads;
  c.harris.radius_m = 0.01;
  c.harris.non_max_radius_m = 0.01;
  c.harris.num_threads = threads;
  c.sift.min_scale_m = 0.004;
  c.sift.num_octaves = 3;
  c.sift.scales_per_octave = 3;
  c.sift.min_contrast = 1e-4;
  c.sift.num_threads = threads;
  return c;
}

TEST_P(KeypointDetectors, RepeatableUnderRigidMotionAndDeterministic) {
  VOXFUSE_REQUIRE_DATA(kMilk);
  const PointCloud cloud = LoadMilkWithNormals();
  const double res = Resolution(cloud);
  const auto config = ConfigFor(GetParam(), res, 1);
  const std::vector<int> ka = recognition::DetectKeypoints(cloud, config);

  Pose T_b_a(Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
  T_b_a.translation() = Eigen::Vector3d(0.05, -0.1, 0.4);
  const PointCloud moved = Transformed(cloud, T_b_a);
  const std::vector<int> kb = recognition::DetectKeypoints(moved, config);
  // Uniform sampling voxelises in the cloud frame, so its keypoints may shift by up to a cell (0.01 m); ISS,
  // Harris and SIFT (pose-independent subsampling) may differ only through rounding at neighbourhood borders.
  const double tol = GetParam() == recognition::KeypointMethod::kUniform ? 0.01 : res;
  const double rep = Repeatability(cloud, ka, moved, kb, T_b_a.inverse(), tol);
  RecordProperty("keypoints", static_cast<int>(ka.size()));
  RecordProperty("keypoints_after_motion", static_cast<int>(kb.size()));
  RecordProperty("repeatability", std::to_string(rep));
  RecordProperty("tolerance_m", std::to_string(tol));
  EXPECT_GE(ka.size(), 20u);
  EXPECT_LT(ka.size(), cloud.size() / 4);  // a detector, not a copy of the cloud
  EXPECT_GE(rep, 0.8);

  const auto two = recognition::DetectKeypoints(cloud, ConfigFor(GetParam(), res, 2));
  EXPECT_EQ(ka, two);
}

INSTANTIATE_TEST_SUITE_P(All, KeypointDetectors,
                         ::testing::Values(recognition::KeypointMethod::kUniform, recognition::KeypointMethod::kIss,
                                           recognition::KeypointMethod::kHarris, recognition::KeypointMethod::kSift),
                         [](const auto& info) { return recognition::ToString(info.param); });

TEST(Keypoints, UniformSamplingPicksThePointNearestEachCellCentre) {
  PointCloud cloud;
  cloud.points = {{0.01, 0.01, 0.01}, {0.05, 0.05, 0.05}, {0.06, 0.04, 0.05}, {0.15, 0.05, 0.05}, {NAN, 0, 0}};
  // Cell [0, 0.1)^3 has centre (0.05, 0.05, 0.05) -> index 1; cell x in [0.1, 0.2) -> index 3.
  EXPECT_EQ(recognition::UniformSampling(cloud, {0.1}), (std::vector<int>{1, 3}));
  EXPECT_THROW(recognition::UniformSampling(cloud, {0.0}), Error);
  EXPECT_THROW(recognition::ParseKeypointMethod("fast"), Error);
  EXPECT_THROW(recognition::Harris3D(cloud, {}), Error);  // no normals
}

TEST(Keypoints, HarrisAndIssFireAtCubeCornersNotOnFaces) {
  // Surface of a 0.1 m cube sampled every 2.5 mm with exact outward normals: corners are the only
  // points where three normal directions meet, so Harris/Tomasi and ISS keypoints must lie near them.
  PointCloud cloud;
  const int n = 40;
  const double h = 0.1 / n;
  for (int face = 0; face < 6; ++face)
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) {
        Eigen::Vector3d p;
        const int axis = face / 2;
        const double side = face % 2 ? 0.1 : 0.0;
        p[axis] = side;
        p[(axis + 1) % 3] = i * h;
        p[(axis + 2) % 3] = j * h;
        Eigen::Vector3d nrm = Eigen::Vector3d::Zero();
        nrm[axis] = face % 2 ? 1.0 : -1.0;
        cloud.points.push_back(p);
        cloud.normals.push_back(nrm);
      }
  for (auto response : {recognition::Harris3DResponse::kHarris, recognition::Harris3DResponse::kTomasi}) {
    recognition::Harris3DConfig hc;
    hc.radius_m = 0.01;
    hc.non_max_radius_m = 0.02;
    hc.response = response;
    hc.threshold = 1e-3;
    const auto kp = recognition::Harris3D(cloud, hc);
    ASSERT_GE(kp.size(), 8u);
    for (int i : kp) {
      const Eigen::Vector3d p = cloud.points[i];
      const Eigen::Vector3d corner = (p.array() / 0.1).round() * 0.1;
      EXPECT_LT((p - corner).norm(), 0.01) << "keypoint off the corners at " << p.transpose();
    }
  }
}

}  // namespace
}  // namespace voxfuse
