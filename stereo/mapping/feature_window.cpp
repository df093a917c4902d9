// EstimationFromStereo's back end on the features: each tracked frame's triangulated points matched to those
// of the frames before it in the window, gated with their covariances, and the window's poses refined together.
#include "feature_keyframe.hpp"
#include "pose_window.hpp"
#include "trackers.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <deque>

namespace voxfuse::stereo::detail {

std::vector<cv::DMatch> MatchPoints(const cv::Mat& da, const std::vector<bool>& ha, const cv::Mat& db,
                                    const std::vector<bool>& hb, double ratio, int max_distance) {
  std::vector<int> ia, ib;
  for (size_t i = 0; i < ha.size(); ++i)
    if (ha[i]) ia.push_back(static_cast<int>(i));
  for (size_t i = 0; i < hb.size(); ++i)
    if (hb[i]) ib.push_back(static_cast<int>(i));
  std::vector<cv::DMatch> out;
  if (ia.size() < 2 || ib.size() < 2) return out;
  cv::Mat sa(static_cast<int>(ia.size()), da.cols, da.type()), sb(static_cast<int>(ib.size()), db.cols, db.type());
  for (size_t i = 0; i < ia.size(); ++i) da.row(ia[i]).copyTo(sa.row(static_cast<int>(i)));
  for (size_t i = 0; i < ib.size(); ++i) db.row(ib[i]).copyTo(sb.row(static_cast<int>(i)));
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> forward;
  std::vector<cv::DMatch> backward;
  matcher.knnMatch(sa, sb, forward, 2);
  matcher.match(sb, sa, backward);
  for (const auto& m : forward) {
    if (m.size() < 2 || !(m[0].distance < ratio * m[1].distance) || m[0].distance > max_distance) continue;
    if (backward[static_cast<size_t>(m[0].trainIdx)].trainIdx != m[0].queryIdx) continue;
    out.emplace_back(ia[static_cast<size_t>(m[0].queryIdx)], ib[static_cast<size_t>(m[0].trainIdx)], m[0].distance);
  }
  return out;
}

struct FeatureWindow::State {
  struct Entry {
    size_t frame = 0;
    Pose T_world_camera = Pose::Identity();
    std::shared_ptr<const FeatureKeyframe> keyframe;
  };
  std::deque<Entry> entries;
  /// Constraints with a and b holding frame numbers (mapped to window slots when solving).
  std::vector<PointPairConstraint> constraints;
};

FeatureWindow::FeatureWindow(const FeatureOdometryConfig& config)
    : config_(config), state_(std::make_unique<State>()) {
  Require(config.window_size >= 2 && config.window_links >= 1 && config.point_pixel_sigma > 0 &&
              config.point_disparity_sigma > 0,
          "FeatureOdometry: the window needs window_size >= 2, window_links >= 1 and positive point sigmas");
}

FeatureWindow::~FeatureWindow() = default;

const Pose* FeatureWindow::RefinedPrevious() const {
  const auto& entries = state_->entries;
  return entries.size() >= 2 ? &entries[entries.size() - 2].T_world_camera : nullptr;
}

void FeatureWindow::Refine(const std::shared_ptr<const FeatureKeyframe>& current, size_t number,
                           FeatureOdometryFrame& frame) {
  const FeatureOdometryConfig& c = config_;
  State& w = *state_;
  constexpr double kChi2Gate = 11.34;  // 3 degrees of freedom, 99 %: pairs farther apart are wrong matches
  const size_t links = std::min(w.entries.size(), static_cast<size_t>(c.window_links));
  for (size_t l = 0; l < links; ++l) {
    const State::Entry& e = w.entries[w.entries.size() - 1 - l];
    const FeatureKeyframe& k = *e.keyframe;
    const Pose T_e_c = e.T_world_camera.inverse() * frame.T_world_camera;
    for (const cv::DMatch& m : MatchPoints(current->descriptors, current->has_point, k.descriptors, k.has_point,
                                           c.ratio, c.max_descriptor_distance)) {
      const size_t ic = static_cast<size_t>(m.queryIdx), ie = static_cast<size_t>(m.trainIdx);
      const Eigen::Vector3d r = T_e_c * current->points[ic] - k.points[ie];
      const Eigen::Matrix3d C =
          T_e_c.linear() * current->covariances[ic] * T_e_c.linear().transpose() + k.covariances[ie];
      if (!(r.dot(C.ldlt().solve(r)) <= kChi2Gate)) continue;
      PointPairConstraint pair;
      pair.a = e.frame, pair.b = number;
      pair.p_a = k.points[ie], pair.p_b = current->points[ic];
      pair.cov_a = k.covariances[ie], pair.cov_b = current->covariances[ic];
      w.constraints.push_back(pair);
    }
  }
  w.entries.push_back({number, frame.T_world_camera, current});
  while (w.entries.size() > static_cast<size_t>(c.window_size)) w.entries.pop_front();
  const size_t first = w.entries.front().frame;
  w.constraints.erase(std::remove_if(w.constraints.begin(), w.constraints.end(),
                                     [&](const PointPairConstraint& p) { return p.a < first || p.b < first; }),
                      w.constraints.end());
  if (w.entries.size() < 2) return;
  std::vector<Pose> poses;
  std::vector<size_t> frame_numbers;
  for (const State::Entry& e : w.entries) poses.push_back(e.T_world_camera), frame_numbers.push_back(e.frame);
  const auto slot = [&](size_t frame_number) {
    return static_cast<size_t>(std::lower_bound(frame_numbers.begin(), frame_numbers.end(), frame_number) -
                               frame_numbers.begin());
  };
  std::vector<PointPairConstraint> local = w.constraints;
  for (PointPairConstraint& p : local) p.a = slot(p.a), p.b = slot(p.b);
  frame.window_cost = RefinePoseWindow(poses, local);
  frame.window_constraints = local.size();
  for (size_t i = 0; i < poses.size(); ++i) w.entries[i].T_world_camera = poses[i];
  frame.T_world_camera = poses.back();
}

}  // namespace voxfuse::stereo::detail
