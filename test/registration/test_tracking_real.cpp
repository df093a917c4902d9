// Frame-to-model tracking of the 150 real 7-Scenes frames from the first shipped pose only.
#include "test_data.hpp"

#include <voxfuse/io/depth_log.hpp>
#include <voxfuse/registration/tracking.hpp>
#include <voxfuse/registration/trajectory_eval.hpp>

#include <gtest/gtest.h>

#include <string>

namespace voxfuse {
namespace {

TEST(TrackingRealData, SevenScenes150FramesFromTheFirstPose) {
  VOXFUSE_REQUIRE_DATA("sevenscenes_tsdf_fusion/frames");
  const io::DepthLog log = io::ReadSevenScenesLog(test::DataPath("sevenscenes_tsdf_fusion"));
  ASSERT_GE(log.frames.size(), 150u);
  VolumeConfig vc;
  vc.voxel_size_m = 0.01;
  vc.truncation_m = 0.04;
  TrackingConfig tc;
  tc.registration.kernel.scale_m = vc.voxel_size_m;
  Volume volume(vc);
  FrameToModelTracker tracker(volume, tc, *log.frames[0].T_world_camera);
  std::vector<Pose> est, gt;
  size_t lost = 0;
  for (size_t i = 0; i < 150; ++i) {
    const TrackingFrameResult r = tracker.AddDepthFrame(io::LoadDepthFrame(log, i), log.camera);
    lost += r.tracked ? 0 : 1;
    est.push_back(r.T_world_sensor);
    gt.push_back(*log.frames[i].T_world_camera);
  }
  const TrajectoryErrors e = EvaluateTrajectory(est, gt);
  RecordProperty("ate_rmse_cm", std::to_string(e.ate_rmse_m * 100));
  EXPECT_EQ(lost, 0u);
  EXPECT_LE(e.ate_rmse_m, 0.03);  // the bar; the shipped poses are themselves KinectFusion-grade (~1 cm)
}

}  // namespace
}  // namespace voxfuse
