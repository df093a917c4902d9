// Stage "elevation_fusion": a tracked frame's stereo points fused into the pipeline's elevation map (dem.tif),
// each with its own height variance propagated from the disparity error, so far points (error ~ z^2) count less.
#include "stages.hpp"

#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/stereo/depth.hpp>

#include <Eigen/Geometry>

#include <sstream>

namespace voxfuse::stereo::detail {

namespace {

/// The rotation from the world (the first left camera) to the map frame: z = `up`, x = the world's x made
/// orthogonal to it, y = z cross x (on a level camera: x right, y forward, z up).
Eigen::Matrix3d MapFromWorld(const Eigen::Vector3d& up) {
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - up.dot(Eigen::Vector3d::UnitX()) * up;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitZ() - up.dot(Eigen::Vector3d::UnitZ()) * up;
  x.normalize();
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = up.cross(x).transpose();
  R.row(2) = up.transpose();
  return R;
}

class ElevationFusionStage : public Stage {
 public:
  ElevationFusionStage(const StageBuild& build, const StereoPointsConfig& points, const Eigen::Vector3d& up)
      : stereo_(build.stereo), points_(points), up_world_(up) {
    T_map_world_.linear() = MapFromWorld(up);
    cloud_.num_threads = build.num_threads;
  }
  std::vector<std::string> Inputs() const override { return {"depth", "pose"}; }
  std::vector<std::string> Outputs() const override { return {"elevation"}; }
  void Process(FrameContext& frame, FigureOfMerit& merit) override {
    CloudIntegrationStats stats;
    if (frame.tracked && frame.elevation) {  // a lost frame's pose is only the prediction
      const StereoPoints points = DisparityToPoints(frame.Get<StereoDepthFrame>("depth")->disparity, stereo_, points_);
      const Eigen::Vector3d up_camera = frame.T_world_camera.rotation().transpose() * up_world_;
      const std::vector<double> variances = HeightVariances(points, up_camera);
      PointCloud cloud;
      cloud.points = points.points;
      // The frame index stands in for the timestamp: the stages do not see the clip's times.
      stats = IntegrateCloud(*frame.elevation, cloud, T_map_world_ * frame.T_world_camera,
                             static_cast<double>(frame.index), cloud_, &variances);
    }
    merit.Add("points", stats.points_fused).Add("gated", stats.points_gated).Add("cells", frame.elevation ? frame.elevation->size() : 0);
  }

 private:
  RectifiedStereo stereo_;
  StereoPointsConfig points_;
  Eigen::Vector3d up_world_;
  Pose T_map_world_ = Pose::Identity();
  CloudIntegrationConfig cloud_;
};

Eigen::Vector3d ParseUp(StageParameters& p) {
  const std::string text = p.Text("up_world", "0 -1 0");
  std::istringstream in(text);
  Eigen::Vector3d up;
  if (!(in >> up.x() >> up.y() >> up.z()) || !(in >> std::ws).eof() || !up.allFinite() || up.norm() < 1e-9)
    p.Fail("up_world", "must be three numbers, not all zero (the first left camera's up), got '" + text + "'");
  return up.normalized();
}

}  // namespace

std::unique_ptr<Stage> MakeElevationFusionStage(StageParameters& p, StageBuild& build) {
  const StereoFusionConfig& depth = DepthSettings(build, "elevation_fusion");
  ElevationMapConfig map;
  map.cell_size_m = p.Real("cell_size_m", 2.0 * build.voxel_size_m, 1e-3, 1e3);
  const Eigen::Vector3d up = ParseUp(p);
  StereoPointsConfig points;
  points.max_depth_m = p.Real("max_depth_m", depth.max_depth_m, 1e-3, depth.max_depth_m);
  points.stride = static_cast<int>(p.Integer("pixel_stride", 2, 1, 64));
  points.disparity_sigma_px = p.Real("disparity_sigma_px", points.disparity_sigma_px, 1e-3, 100.0);
  if (build.elevation) throw Error("only one elevation_fusion stage per pipeline");
  build.elevation = map;
  return std::make_unique<ElevationFusionStage>(build, points, up);
}

}  // namespace voxfuse::stereo::detail
