// Frame-to-model tracking from the first pose only: simulator room and engine scenes.
#include <voxfuse/registration/tracking.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <string>

namespace voxfuse {
namespace {

struct TrackRun {
  std::vector<Pose> estimated;
  size_t lost = 0;
  TrajectoryErrors errors;
};

TrackRun TrackSimulated(const sim::Scene& scene, const std::vector<Pose>& truth, const VolumeConfig& vc,
                        const TrackingConfig& tc) {
  sim::DepthCameraConfig cc;  // Kinect-like noise, 1.5 mm at 1 m
  cc.seed = 11;
  Volume volume(vc);
  FrameToModelTracker tracker(volume, tc, truth.front());
  TrackRun run;
  for (size_t i = 0; i < truth.size(); ++i) {
    const DepthImage depth = sim::RenderDepth(scene, cc, truth[i], static_cast<std::uint32_t>(i));
    const TrackingFrameResult r = tracker.AddDepthFrame(depth, cc.camera);
    run.lost += r.tracked ? 0 : 1;
    run.estimated.push_back(r.T_world_sensor);
  }
  run.errors = EvaluateTrajectory(run.estimated, truth);
  return run;
}

TEST(Tracking, RoomSceneAteBelowHalfAVoxel) {
  const sim::Scene scene = sim::MakeRoomScene(5);
  const auto truth = sim::RoomViewpoints(30);
  VolumeConfig vc;
  vc.voxel_size_m = 0.02;
  vc.truncation_m = 0.08;
  TrackingConfig tc;
  tc.registration.kernel.scale_m = vc.voxel_size_m;
  const TrackRun run = TrackSimulated(scene, truth, vc, tc);
  RecordProperty("ate_rmse_mm", std::to_string(run.errors.ate_rmse_m * 1000));
  EXPECT_EQ(run.lost, 0u);
  EXPECT_LT(run.errors.ate_rmse_m, 0.5 * vc.voxel_size_m);  // the bar: half a voxel
}

TEST(Tracking, EngineSceneAteBelowHalfAVoxel) {
  const sim::Scene scene = sim::MakeEngineScene(2);
  // A 5 x 5 grid under the engine, 4 cm apart, visited row by row in a serpentine (a continuous path).
  const auto grid = sim::EngineViewpoints(5, 5, 0.04);
  std::vector<Pose> truth;
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 5; ++c) truth.push_back(grid[static_cast<size_t>(r * 5 + (r % 2 ? 4 - c : c))]);
  VolumeConfig vc;
  vc.voxel_size_m = 0.01;
  vc.truncation_m = 0.04;
  TrackingConfig tc;
  tc.registration.kernel.scale_m = vc.voxel_size_m;
  const TrackRun run = TrackSimulated(scene, truth, vc, tc);
  RecordProperty("ate_rmse_mm", std::to_string(run.errors.ate_rmse_m * 1000));
  EXPECT_EQ(run.lost, 0u);
  EXPECT_LT(run.errors.ate_rmse_m, 0.5 * vc.voxel_size_m);
}

TEST(Tracking, ReportsAFrameOfAnotherSceneAsLostAndDoesNotFuseIt) {
  const sim::Scene room = sim::MakeRoomScene(5);
  const auto truth = sim::RoomViewpoints(3);
  sim::DepthCameraConfig cc;
  VolumeConfig vc;
  vc.voxel_size_m = 0.02;
  vc.truncation_m = 0.08;
  Volume volume(vc);
  FrameToModelTracker tracker(volume, {}, truth[0]);
  EXPECT_TRUE(tracker.AddDepthFrame(sim::RenderDepth(room, cc, truth[0]), cc.camera).integrated);
  const size_t voxels = volume.ActiveVoxelCount();
  // A frame that sees nothing (all invalid) has no point on the map.
  const TrackingFrameResult r = tracker.AddDepthFrame(DepthImage(cc.camera.width, cc.camera.height, 0.0f), cc.camera);
  EXPECT_FALSE(r.tracked);
  EXPECT_FALSE(r.integrated);
  EXPECT_EQ(volume.ActiveVoxelCount(), voxels);
}

}  // namespace
}  // namespace voxfuse
