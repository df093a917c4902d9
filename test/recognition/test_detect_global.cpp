// Global registration of real scan pairs from arbitrary starting poses against their published alignment.
#include "global_registration_fixture.hpp"

#include <test_data.hpp>

#include <gtest/gtest.h>

#include <random>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

Pose RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));  // uniform on SO(3)
  Pose T = Pose::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return T;
}

// Each trial rotates the source by a random rotation (and shifts it up to 20 cm); the registration must undo
// it. The bar: >= 90 % of trials within 1 deg and 2 mm after ICP.
void CheckBunnyPair(const std::string& source_file, int trials) {
  const auto dir = test::DataPath("stanford_bunny_scans");
  const PointCloud target = io::ReadPointCloud(dir / "bun000.ply");
  const PointCloud source = io::ReadPointCloud(dir / source_file);
  const Pose T_000_src = test::BunnyPose((dir / "bun.conf").string(), "bun000.ply").inverse() *
                         test::BunnyPose((dir / "bun.conf").string(), source_file);
  std::mt19937 rng(2024);
  int ok = 0;
  for (int t = 0; t < trials; ++t) {
    const Pose T_moved_src = RandomRotation(rng);
    auto config = test::BunnyGlobalConfig();
    config.ransac.seed = static_cast<std::uint64_t>(t);
    const auto r = vr::GlobalRegistration(Transformed(source, T_moved_src), target, config);
    const Pose truth = T_000_src * T_moved_src.inverse();
    const double terr = (r.T_target_source.translation() - truth.translation()).norm();
    const double rerr = test::RotationErrorDeg(r.T_target_source, truth);
    if (terr <= 0.002 && rerr <= 1.0)
      ++ok;
    else
      ADD_FAILURE() << source_file << " trial " << t << ": " << terr * 1e3 << " mm, " << rerr << " deg (reported, "
                    << "counted against the 90 % bar)";
  }
  EXPECT_GE(ok, static_cast<int>(std::ceil(0.9 * trials))) << source_file;
}

}  // namespace

TEST(GlobalRegistration, BunnyPairsFromRandomRotations) {
  VOXFUSE_REQUIRE_DATA("stanford_bunny_scans/bun.conf");
  CheckBunnyPair("bun045.ply", 5);
  CheckBunnyPair("bun315.ply", 5);
}

TEST(GlobalRegistration, RedKitchenPairFromIdentity) {
  VOXFUSE_REQUIRE_DATA("3dmatch_redkitchen_pair/redkitchen_gt.log");
  const auto dir = test::DataPath("3dmatch_redkitchen_pair");
  const PointCloud target = io::ReadPointCloud(dir / "cloud_bin_0.ply");
  const PointCloud source = io::ReadPointCloud(dir / "cloud_bin_4.ply");
  const Pose truth = test::GtLogPose((dir / "redkitchen_gt.log").string(), 0, 4);
  const auto r = vr::GlobalRegistration(source, target, test::KitchenGlobalConfig());
  // The bar: within 2 deg and 5 cm after ICP (3DMatch itself counts 15 deg / 30 cm as registered).
  EXPECT_LE((r.T_target_source.translation() - truth.translation()).norm(), 0.05);
  EXPECT_LE(test::RotationErrorDeg(r.T_target_source, truth), 2.0);
}
