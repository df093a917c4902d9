// Internal to stereo_mapping: the stage implementations' factories (one file each, listed in stage_registry.cpp)
// and the helpers they share.
#pragma once

#include <voxfuse/stereo/pipeline.hpp>

#include <memory>

namespace voxfuse::stereo::detail {

std::unique_ptr<Stage> MakeStereoDepthStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeTsdfFusionStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeSdfTrackerStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeIcpStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeHarrisKeypointsStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeShotRansacStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeKeypointIcpStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeOrbFeaturesStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakePnpStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakePoseWindowStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeElevationFusionStage(StageParameters& parameters, StageBuild& build);
std::unique_ptr<Stage> MakeBundleAdjustmentStage(StageParameters& parameters, StageBuild& build);

/// The depth stage's settings, which every later stage builds on. @throw voxfuse::Error naming `who` when no
/// depth stage came before.
const StereoFusionConfig& DepthSettings(const StageBuild& build, const char* who);

/// Farthest registered depth: `key` [m] from the parameters, 0 = the depth stage's max_depth_m.
double RegistrationDepth(StageParameters& parameters, const StageBuild& build, double fallback);

}  // namespace voxfuse::stereo::detail
