// The "bundle_adjustment" stage (AdjustmentFromStereo's back end): the window of the last poses and the points
// of the features tracked across it adjusted together on their stereo reprojections (FeatureBundle, Ceres).
#include "feature_keyframe.hpp"
#include "stages.hpp"
#include "trackers.hpp"

namespace voxfuse::stereo::detail {

namespace {

class BundleAdjustmentStage : public Stage {
 public:
  BundleAdjustmentStage(const RectifiedStereo& stereo, const FeatureOdometryConfig& config,
                        const BundleWindowConfig& bundle, double gate_px)
      : window_(stereo, config, bundle, gate_px) {}
  std::vector<std::string> Inputs() const override { return {"features", "pose"}; }
  std::vector<std::string> Outputs() const override { return {"pose"}; }
  void Process(FrameContext& frame, FigureOfMerit& merit) override {
    FeatureOdometryFrame f;
    BundleWindowResult r;
    if (frame.tracked) {
      f.T_world_camera = frame.T_world_camera;
      window_.Refine(frame.Get<FeatureKeyframe>("features"), frame.index, f, r);
      frame.T_world_camera = f.T_world_camera;
      frame.T_world_previous_refined = window_.RefinedPrevious();
    }
    merit.Add("observations", r.observations).Add("points", r.points).Add("rejected", r.rejected)
        .Add("initial_cost", r.initial_cost).Add("cost", r.final_cost);
  }

 private:
  FeatureBundle window_;
};

}  // namespace

std::unique_ptr<Stage> MakeBundleAdjustmentStage(StageParameters& p, StageBuild& build) {
  FeatureOdometryConfig c;
  DepthSettings(build, "bundle_adjustment");
  c.max_descriptor_distance = static_cast<int>(p.Integer("max_descriptor_distance", c.max_descriptor_distance, 0, 256));
  c.ratio = p.Real("ratio", c.ratio, 1e-6, 1.0);
  c.window_size = static_cast<int>(p.Integer("window_size", 5, 2, 1000));
  c.window_links = static_cast<int>(p.Integer("window_links", c.window_links, 1, 1000));
  BundleWindowConfig b;
  b.iterations = static_cast<int>(p.Integer("iterations", b.iterations, 1, 1000));
  b.huber_px = p.Real("huber_px", b.huber_px, 1e-6, 1000.0);
  b.outlier_px = p.Real("outlier_px", b.outlier_px, 0.0, 1000.0);
  const double gate_px = p.Real("gate_px", 4.0, 1e-6, 1000.0);
  return std::make_unique<BundleAdjustmentStage>(build.stereo, c, b, gate_px);
}

}  // namespace voxfuse::stereo::detail
