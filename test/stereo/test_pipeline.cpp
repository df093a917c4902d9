// Pipelines from files (stereo/pipeline.hpp): the shipped pipelines/*.yaml parse and build for both clip
// layouts, bad files are refused with the file and the key named, the motion model's two lost-frame policies,
// and a shipped file gives exactly the poses of the odometry class with the CLI's settings on 4 KITTI frames.
#include <voxfuse/io/trajectory_io.hpp>
#include <voxfuse/stereo/calibration.hpp>
#include <voxfuse/stereo/feature_odometry.hpp>
#include <voxfuse/stereo/pipeline.hpp>
#include <voxfuse/stereo/sdf_odometry.hpp>

#include "stereo_test_util.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace voxfuse::stereo {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorWith;

const fs::path kPipelines = VOXFUSE_PIPELINES;
const char* const kShipped[] = {"SdfTrackingFromStereo",    "DenseRegistrationFromStereo", "RegistrationFromStereo",
                                "SparseRegistrationFromStereo", "ReconstructionFromStereo", "EstimationFromStereo",
                                "AdjustmentFromStereo"};

RectifiedStereo Rig() {  // KITTI 06's rectified rig
  RectifiedStereo s;
  s.camera = {1226, 370, 707.0912, 707.0912, 601.8873, 183.1104};
  s.baseline = 0.5372;
  return s;
}

TEST(PipelineFiles, ShippedFilesParseAndBuildForBothLayouts) {
  for (const char* name : kShipped) {
    for (const char* layout : {"kitti", "euroc"}) {
      const PipelineSpec spec = ReadPipelineFile(kPipelines / (std::string(name) + ".yaml"), layout);
      EXPECT_EQ(spec.name, name);
      const Pipeline pipeline(spec, Rig(), 1);
      const std::vector<std::string> stages = pipeline.stage_names();
      ASSERT_GE(stages.size(), 3u) << name;
      EXPECT_EQ(stages.front(), "disparity") << name;
      ASSERT_EQ(stages.end() - std::find(stages.begin(), stages.end(), "fusion"), 2) << name;
      EXPECT_EQ(stages.back(), "elevation") << name;  // the map, then the DEM
      EXPECT_DOUBLE_EQ(pipeline.voxel_size_m(), std::string(layout) == "kitti" ? 0.1 : 0.02) << name;
      // every parameter spelled out, so a file shows all its implementation's settings
      for (const std::string& key : pipeline.defaulted_parameters()) ADD_FAILURE() << name << ": " << key << " not given";
    }
  }
}

const char* const kGood = R"(pipeline: Small
map:
  voxel_size_m: {kitti: 0.1, euroc: 0.02}
stages:
  - name: disparity
    implementation: stereo_depth
    parameters: {num_disparities: 128}
  - name: registration
    implementation: icp
    parameters: {pixel_stride: 2}
  - name: fusion
    implementation: tsdf_fusion
)";

void ExpectRefused(const std::string& text, std::initializer_list<std::string> fragments,
                   const std::string& layout = "kitti") {
  ExpectErrorWith([&] { Pipeline(ParsePipelineText(text, "bad.yaml", layout), Rig(), 1); }, fragments);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(PipelineFiles, BadFilesNameTheFileAndTheKey) {
  EXPECT_NO_THROW(Pipeline(ParsePipelineText(kGood, "good.yaml", "kitti"), Rig(), 1));
  // unknown stage implementation: the stage, the name given and the ones this build has
  ExpectRefused(Replace(kGood, "implementation: icp", "implementation: nope"),
                {"bad.yaml", "stages[1]", "registration", "unknown implementation 'nope'", "sdf_tracker"});
  // wrong parameter types
  ExpectRefused(Replace(kGood, "pixel_stride: 2", "pixel_stride: two"),
                {"bad.yaml", "stages[1]", "pixel_stride", "whole number", "two"});
  ExpectRefused(Replace(kGood, "num_disparities: 128", "num_disparities: 1.5"), {"bad.yaml", "num_disparities"});
  ExpectRefused(Replace(kGood, "pixel_stride: 2", "pixel_stride: [2, 3]"), {"bad.yaml", "pixel_stride"});
  ExpectRefused(Replace(kGood, "voxel_size_m: {kitti: 0.1, euroc: 0.02}", "voxel_size_m: fine"),
                {"bad.yaml", "map", "voxel_size_m", "number", "fine"});
  // out of range, unknown key, a layout without a value
  ExpectRefused(Replace(kGood, "pixel_stride: 2", "pixel_stride: 0"), {"bad.yaml", "pixel_stride", "1..64"});
  ExpectRefused(Replace(kGood, "pixel_stride: 2", "pixel_strid: 2"), {"bad.yaml", "unknown parameter 'pixel_strid'"});
  ExpectRefused(kGood, {"bad.yaml", "voxel_size_m", "layout 'tum'"}, "tum");
  // missing or empty stages, a stage without an implementation, a typo in a top-level key
  ExpectRefused("pipeline: Empty\n", {"bad.yaml", "missing 'stages'"});
  ExpectRefused("pipeline: Empty\nstages: []\n", {"bad.yaml", "'stages' must be a non-empty list"});
  ExpectRefused(Replace(kGood, "    implementation: icp\n", ""), {"bad.yaml", "stages[1]", "missing 'implementation'"});
  ExpectRefused(Replace(kGood, "stages:", "stage:"), {"bad.yaml", "unknown key 'stage'"});
  // a stage before the stage that gives its input; no stage giving the pose
  ExpectRefused(Replace(kGood, "  - name: disparity\n    implementation: stereo_depth\n    parameters: {num_disparities: 128}\n", ""),
                {"bad.yaml", "registration", "needs a depth stage"});
  ExpectRefused(Replace(kGood, "  - name: registration\n    implementation: icp\n    parameters: {pixel_stride: 2}\n", ""),
                {"bad.yaml", "fusion", "needs 'pose'"});
  // a registration whose keypoint stage lacks what it needs (SHOT descriptors)
  const std::string keypoints = Replace(kGood, "    implementation: icp\n    parameters: {pixel_stride: 2}\n",
                                        "    implementation: shot_ransac_registration\n");
  ExpectRefused(keypoints, {"bad.yaml", "registration", "needs a harris3d_keypoints stage"});
  ExpectRefused(Replace(keypoints, "  - name: registration\n",
                        "  - name: keypoints\n    implementation: harris3d_keypoints\n"
                        "    parameters: {descriptors: none}\n  - name: registration\n"),
                {"bad.yaml", "registration", "descriptors: shot"});
  // YAML syntax: the file and the line
  ExpectRefused("pipeline: X\nstages:\n  - name: [unclosed\n", {"bad.yaml:"});
  // a file that is not there
  ExpectErrorWith([] { ReadPipelineFile("/nonexistent/x.yaml", "kitti"); }, {"/nonexistent/x.yaml"});
}

TEST(PipelineFiles, OverridesReachTheSectionsThatListTheKey) {
  const PipelineSpec spec = ParsePipelineText(kGood, "good.yaml", "kitti");
  const std::vector<std::string> defaulted = Pipeline(spec, Rig(), 1).defaulted_parameters();
  EXPECT_NE(std::find(defaulted.begin(), defaulted.end(), "registration.objective"), defaulted.end());
  EXPECT_EQ(std::find(defaulted.begin(), defaulted.end(), "registration.pixel_stride"), defaulted.end());
  const Pipeline pipeline(spec, Rig(), 1, {{"map", "voxel_size_m", "0.25"}});
  EXPECT_DOUBLE_EQ(pipeline.voxel_size_m(), 0.25);
  ExpectErrorWith([&] { Pipeline(spec, Rig(), 1, {{"", "pixel_stride", "x"}}); }, {"good.yaml", "pixel_stride", "'x'"});
  ExpectErrorWith([&] { Pipeline(spec, Rig(), 1, {{"nostage", "k", "1"}}); }, {"good.yaml", "nostage"});
}

Pose Step(double z) {
  Pose T = Pose::Identity();
  T.translation() = Eigen::Vector3d(0, 0, z);
  return T;
}

TEST(MotionModel, HoldKeepsTheLastTrackedFrameAndItsMotion) {
  MotionModel m;  // hold, constant velocity
  EXPECT_TRUE(m.Predicted().isApprox(Pose::Identity()));
  m.Tracked(Pose::Identity());
  m.Tracked(Step(1.0));
  EXPECT_TRUE(m.has_motion());
  EXPECT_TRUE(m.Predicted().isApprox(Step(2.0)));
  m.Lost();  // the reference stays frame 1, the prediction applies the motion twice
  EXPECT_TRUE(m.reference().isApprox(Step(1.0)));
  EXPECT_TRUE(m.Predicted().isApprox(Step(3.0)));
  m.Tracked(Step(3.5));  // after a lost frame the motion before it is kept
  EXPECT_TRUE(m.Predicted().isApprox(Step(4.5)));
  const Pose refined = Step(3.25);
  m.Tracked(Step(4.5), &refined);  // a window's refined previous pose measures the motion
  EXPECT_TRUE(m.Predicted().isApprox(Step(5.75)));
  EXPECT_EQ(m.frames(), 5u);
}

TEST(MotionModel, CoastMovesTheReferenceOnWithThePrediction) {
  MotionModelConfig c;
  c.lost_frames = LostFramePolicy::kCoast;
  MotionModel m(c);
  m.Tracked(Pose::Identity());
  EXPECT_FALSE(m.has_motion());
  m.Tracked(Step(1.0));
  m.Lost();
  EXPECT_FALSE(m.has_motion());
  EXPECT_TRUE(m.reference().isApprox(Step(2.0)));
  EXPECT_TRUE(m.Predicted().isApprox(Step(3.0)));
  m.Tracked(Step(2.5));  // the motion is measured from the coasted pose
  EXPECT_TRUE(m.Predicted().isApprox(Step(3.0)));
  EXPECT_EQ(LostFramePolicyFromString("coast"), LostFramePolicy::kCoast);
  ExpectErrorWith([] { LostFramePolicyFromString("drift"); }, {"drift"});
}

struct Frames {
  std::vector<GreyImage> left, right;
  RectifiedStereo stereo;
};

Frames Kitti06(size_t count) {
  const auto dir = test::DataPath("stereo_vo_kitti06");
  Frames f;
  for (size_t i = 0; i < count; ++i) {
    char file[32];
    std::snprintf(file, sizeof(file), "%06zu.png", i);
    f.left.push_back(ReadGrey(dir / "left" / file));
    f.right.push_back(ReadGrey(dir / "right" / file));
  }
  f.stereo = ReadKittiStereo(dir / "calib.txt", f.left[0].width, f.left[0].height);
  return f;
}

std::vector<Pose> RunFile(const std::string& name, const Frames& f) {
  Pipeline pipeline(ReadPipelineFile(kPipelines / (name + ".yaml"), "kitti"), f.stereo, 2);
  std::vector<Pose> poses;
  for (size_t i = 0; i < f.left.size(); ++i) {
    const Pipeline::Frame frame = pipeline.AddFrame(f.left[i], f.right[i]);
    EXPECT_TRUE(frame.tracked) << name << " frame " << i;
    poses.push_back(frame.T_world_camera);
  }
  return poses;
}

void ExpectSamePoses(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(a[i].matrix(), b[i].matrix()) << "frame " << i;  // the same code on the same input: bit-identical
}

// The file's values are the classes' defaults with the settings `voxfuse stereo` used for KITTI before the
// pipelines were files (voxel 0.1 m, 128 disparities, depth 1..40 m, registration to 25 m).
TEST(PipelineFiles, SdfTrackingFileEqualsTheOdometryClass) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const Frames f = Kitti06(4);
  SdfOdometryConfig c;
  c.disparity.num_disparities = 128;
  c.registration.kernel.scale_m = c.voxel_size_m;
  c.num_threads = 2;
  SdfOdometry odometry(f.stereo, c);
  std::vector<Pose> expected;
  for (size_t i = 0; i < f.left.size(); ++i) expected.push_back(odometry.AddFrame(f.left[i], f.right[i]).T_world_camera);
  EXPECT_GT(expected.back().translation().z(), 2.5);  // the car drives ~3.6 m forward over the 4 frames
  ExpectSamePoses(RunFile("SdfTrackingFromStereo", f), expected);
}

TEST(PipelineFiles, ReconstructionFileEqualsTheOdometryClass) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const Frames f = Kitti06(4);
  FeatureOdometryConfig c;
  c.disparity.num_disparities = 128;
  c.num_threads = 2;
  FeatureOdometry odometry(f.stereo, c);
  std::vector<Pose> expected;
  for (size_t i = 0; i < f.left.size(); ++i) expected.push_back(odometry.AddFrame(f.left[i], f.right[i]).T_world_camera);
  EXPECT_GT(expected.back().translation().z(), 2.5);
  ExpectSamePoses(RunFile("ReconstructionFromStereo", f), expected);
}

// KITTI's cameras ride 1.65 m above the road (Geiger et al., IJRR 2013, fig. 3), so in the DEM (z up from the
// first left camera) the road under the car at frame k lies 1.65 m below its ground-truth camera centre (the road
// climbs 0.5 m over the clip). Measured: 5 cm below that at 7 m ahead to 9 cm at 13 m (the stereo road leans
// 0.4 degree less than the ground-truth path). Bound 0.12 m: that lean to 14 m plus 0.02 m of camera height
// (car pitch and load); a wrong up axis or origin misses by metres.
TEST(ElevationStage, PutsTheRoadOneCameraHeightBelowTheGroundTruthCameras) {
  VOXFUSE_REQUIRE_DATA("stereo_vo_kitti06");
  const Frames f = Kitti06(4);
  Pipeline pipeline(ReadPipelineFile(kPipelines / "ReconstructionFromStereo.yaml", "kitti"), f.stereo, 2);
  for (size_t i = 0; i < f.left.size(); ++i) pipeline.AddFrame(f.left[i], f.right[i]);
  const ElevationMap* dem = pipeline.elevation_map();
  ASSERT_NE(dem, nullptr);
  const io::Trajectory truth = io::ReadKittiTrajectory(test::DataPath("stereo_vo_kitti06") / "poses.txt");
  size_t checked = 0;
  for (const Pose& T : truth.poses) {
    const Eigen::Vector3d c = T.translation();  // camera x right, y down, z forward = DEM x, -z, y
    if (c.z() < 6.0 || c.z() > 14.0) continue;  // the road the 4 fused frames saw best
    std::vector<double> road;
    for (const CellKey& key : dem->keys()) {
      const auto z = dem->ElevationWorld(key);
      if (z && (dem->CellCenterWorld(key) - Eigen::Vector2d(c.x(), c.z())).norm() < 1.0) road.push_back(*z);
    }
    ASSERT_GT(road.size(), 40u) << "camera at " << c.transpose();  // a 1 m disc holds ~78 cells of 0.2 m
    std::nth_element(road.begin(), road.begin() + road.size() / 2, road.end());
    EXPECT_NEAR(road[road.size() / 2], -c.y() - 1.65, 0.12) << "camera at " << c.transpose();
    ++checked;
  }
  EXPECT_GE(checked, 5u);
}

TEST(ElevationStage, RefusesAnUpThatIsNotAVector) {
  const std::string text =
      "pipeline: X\nstages:\n"
      "  - {name: d, implementation: stereo_depth}\n"
      "  - {name: r, implementation: icp}\n"
      "  - {name: e, implementation: elevation_fusion, parameters: {up_world: \"0 0\"}}\n";
  ExpectErrorWith([&] { Pipeline(ParsePipelineText(text, "x.yaml", "kitti"), Rig(), 1); },
                  {"x.yaml", "up_world", "0 0"});
}

}  // namespace
}  // namespace voxfuse::stereo
