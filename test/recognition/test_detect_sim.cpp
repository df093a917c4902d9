// The oil-filter triplet in fused simulator engines, for each keypoint detector, against the scene truth.
#include "engine_fixture.hpp"

#include <gtest/gtest.h>

#include <string>

namespace vr = voxfuse::recognition;
using namespace voxfuse;

namespace {

constexpr double kVoxel = 0.005;

// Seeds 1..kSeeds, every detector on each: the first engines, a rule that does not depend on which ones an
// earlier version missed. kSeeds is what the test time allows (one case per seed, each fuses its engine once
// and runs the four detectors; bench/recognition/RESULTS.md has the timing). Seeds above kSeeds are left to
// tools/recognition/eval_detect_sim (seeds 1-10 and the held-out 11-20).
constexpr std::uint32_t kSeeds = 4;

class DetectEngine : public ::testing::TestWithParam<std::uint32_t> {};

// The bar: translation <= 1 cm and rotation <= 2 deg, and no wrong pose verified.
TEST_P(DetectEngine, EveryDetectorFindsTripletWithinOneCentimetreAndTwoDegrees) {
  const std::uint32_t seed = GetParam();
  static const PointCloud model = test::TripletModel(kVoxel);
  const auto engine = test::FuseEngine(seed, kVoxel);
  for (vr::KeypointMethod method : {vr::KeypointMethod::kUniform, vr::KeypointMethod::kIss, vr::KeypointMethod::kHarris,
                                    vr::KeypointMethod::kSift}) {
    const std::string name = vr::ToString(method);
    SCOPED_TRACE(name + ", seed " + std::to_string(seed));
    const auto result =
        vr::DetectPart(vr::DetectionScene::FromVolume(*engine.volume), model, test::EngineDetectConfig(method, kVoxel));
    const auto& instances = result.instances;
    ASSERT_FALSE(instances.empty());
    EXPECT_TRUE(instances.front().verified);
    const auto err = test::ErrorOf(instances.front().T_scene_model, engine.T_world_part);
    EXPECT_LE(err.translation_m, 0.01);
    EXPECT_LE(err.rotation_deg, 2.0);
    RecordProperty(name + "_translation_error_mm", std::to_string(1e3 * err.translation_m));
    RecordProperty(name + "_rotation_error_deg", std::to_string(err.rotation_deg));
    RecordProperty(name + "_seconds", std::to_string(result.stats.seconds_prepare + result.stats.seconds_shot +
                                                     result.stats.seconds_match + result.stats.seconds_group +
                                                     result.stats.seconds_refine));
    // A wrong pose must not pass verification: every verified instance other than the best is a duplicate-free
    // alternative, and on this scene (one triplet) none may be verified far from the truth.
    for (size_t i = 1; i < instances.size(); ++i) {
      if (!instances[i].verified) continue;
      const auto e = test::ErrorOf(instances[i].T_scene_model, engine.T_world_part);
      EXPECT_LE(e.translation_m, 0.02) << "a wrong pose passed verification";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(FirstSeeds, DetectEngine, ::testing::Range<std::uint32_t>(1, kSeeds + 1),
                         [](const ::testing::TestParamInfo<std::uint32_t>& info) {
                           return "seed" + std::to_string(info.param);
                         });

}  // namespace
