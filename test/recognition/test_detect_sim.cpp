// The oil-filter triplet in fused simulator engines, for each keypoint detector, against the scene truth.
#include "engine_fixture.hpp"

#include <gtest/gtest.h>

#include <initializer_list>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

constexpr double kVoxel = 0.005;

// The bar: translation <= 1 cm and rotation <= 2 deg. The unit test runs one or two seeds per detector
// (runtime), among them the engines greedy grouping missed (uniform 10, ISS 9, SIFT 4 and 9); the full 4 x 10
// table comes from bench/recognition/eval_detect_sim (bench/recognition/RESULTS.md).
void ExpectFindsTriplet(vr::KeypointMethod method, std::initializer_list<std::uint32_t> seeds) {
  const PointCloud model = test::TripletModel(kVoxel);
  for (std::uint32_t seed : seeds) {
    const auto engine = test::FuseEngine(seed, kVoxel);
    const auto instances =
        vr::DetectPart(vr::DetectionScene::FromVolume(*engine.volume), model, test::EngineDetectConfig(method, kVoxel));
    ASSERT_FALSE(instances.empty()) << "seed " << seed;
    EXPECT_TRUE(instances.front().verified) << "seed " << seed;
    const auto err = test::ErrorOf(instances.front().T_scene_model, engine.T_world_part);
    EXPECT_LE(err.translation_m, 0.01) << "seed " << seed;
    EXPECT_LE(err.rotation_deg, 2.0) << "seed " << seed;
    // A wrong pose must not pass verification: every verified instance other than the best is a duplicate-free
    // alternative, and on this scene (one triplet) none may be verified far from the truth.
    for (size_t i = 1; i < instances.size(); ++i) {
      if (!instances[i].verified) continue;
      const auto e = test::ErrorOf(instances[i].T_scene_model, engine.T_world_part);
      EXPECT_LE(e.translation_m, 0.02) << "seed " << seed << ": a wrong pose passed verification";
    }
  }
}

TEST(DetectEngineUniform, FindsTripletWithinOneCentimetreAndTwoDegrees) {
  ExpectFindsTriplet(vr::KeypointMethod::kUniform, {1u, 10u});
}

TEST(DetectEngineIss, FindsTripletWithinOneCentimetreAndTwoDegrees) {
  ExpectFindsTriplet(vr::KeypointMethod::kIss, {9u});
}

TEST(DetectEngineHarris, FindsTripletWithinOneCentimetreAndTwoDegrees) {
  ExpectFindsTriplet(vr::KeypointMethod::kHarris, {1u});
}

TEST(DetectEngineSift, FindsTripletWithinOneCentimetreAndTwoDegrees) {
  ExpectFindsTriplet(vr::KeypointMethod::kSift, {4u, 9u});
}

}  // namespace
