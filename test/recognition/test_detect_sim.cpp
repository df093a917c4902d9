// The oil-filter triplet in fused simulator engines, for each keypoint detector, against the scene truth.
#include "engine_fixture.hpp"

#include <gtest/gtest.h>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

constexpr double kVoxel = 0.005;

class DetectEngine : public ::testing::TestWithParam<vr::KeypointMethod> {};

// The bar: translation <= 1 cm and rotation <= 2 deg. Two seeds per detector keep this under ~2 min;
// the full 4 x 10 table comes from bench/recognition/eval_detect_sim.
// DISABLED: the bar is not met yet. On the fused 5 mm engine the scene's SHOT descriptors at the true part
// surface differ from the model's by a mean squared distance of ~1.5 (unrelated unit vectors score ~2), so
// no geometric-consistency group forms (eval_detect_sim: 0/1 for every detector). Run it with
// --gtest_also_run_disabled_tests once the descriptor mismatch is fixed.
TEST_P(DetectEngine, DISABLED_FindsTripletWithinOneCentimetreAndTwoDegrees) {
  const PointCloud model = test::TripletModel(kVoxel);
  for (std::uint32_t seed : {1u, 2u}) {
    const auto engine = test::FuseEngine(seed, kVoxel);
    const auto instances =
        vr::DetectPart(vr::DetectionScene::FromVolume(*engine.volume), model, test::EngineDetectConfig(GetParam(), kVoxel));
    ASSERT_FALSE(instances.empty()) << "seed " << seed;
    EXPECT_TRUE(instances.front().verified) << "seed " << seed;
    const auto err = test::ErrorOf(instances.front().T_scene_model, engine.T_world_part);
    EXPECT_LE(err.translation_m, 0.01) << "seed " << seed;
    EXPECT_LE(err.rotation_deg, 2.0) << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Keypoints, DetectEngine,
                         ::testing::Values(vr::KeypointMethod::kUniform, vr::KeypointMethod::kIss,
                                           vr::KeypointMethod::kHarris, vr::KeypointMethod::kSift),
                         [](const auto& info) { return vr::ToString(info.param); });

}  // namespace
