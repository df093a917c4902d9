// AdjustmentFromStereo's back end on the features: each tracked frame's triangulated features matched to those
// of the last frames of the window, extending their tracks (a match joins the track only if the track's point
// reprojects near it at the frame's PnP pose), then the window's poses and the tracks' points bundle-adjusted.
#include "feature_keyframe.hpp"
#include "trackers.hpp"

#include <voxfuse/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>

namespace voxfuse::stereo::detail {

namespace {

/// Keypoint i's stereo observation in the geometric frame: the right column from its point's depth, so the
/// rig's disparity offset (already in the triangulation) is applied once.
BundleObservation ObservationOf(const FeatureKeyframe& k, size_t i, const RectifiedStereo& stereo) {
  BundleObservation o;
  const cv::KeyPoint& p = k.keypoints[i];
  o.u = p.pt.x, o.v = p.pt.y;
  o.u_right = o.u - stereo.camera.fx * stereo.baseline / k.points[i].z();
  o.scale = std::pow(1.2, p.octave);
  return o;
}

/// The observation lies within gate_px x scale of the point's projection at T_world_camera, in both images.
bool Reprojects(const Eigen::Vector3d& X_world, const Pose& T_world_camera, const BundleObservation& o,
                const RectifiedStereo& stereo, double gate_px) {
  const Eigen::Vector3d p = T_world_camera.inverse() * X_world;
  if (!(p.z() > 0)) return false;
  const PinholeCamera& c = stereo.camera;
  const double u = c.fx * p.x() / p.z() + c.cx, v = c.fy * p.y() / p.z() + c.cy;
  const double ur = c.fx * (p.x() - stereo.baseline) / p.z() + c.cx;
  const double e2 = (u - o.u) * (u - o.u) + (v - o.v) * (v - o.v) + (ur - o.u_right) * (ur - o.u_right);
  const double g = gate_px * o.scale;
  return e2 <= g * g;
}

}  // namespace

struct FeatureBundle::State {
  struct Observation {
    size_t frame = 0;
    BundleObservation observation;  ///< pose index set when solving
  };
  struct Track {
    Eigen::Vector3d point_world = Eigen::Vector3d::Zero();
    std::vector<Observation> observations;  ///< by frame number, one per frame
  };
  struct Entry {
    size_t frame = 0;
    Pose T_world_camera = Pose::Identity();
    std::shared_ptr<const FeatureKeyframe> keyframe;
    std::vector<long> track_of;  ///< per keypoint, its track's id or -1
  };
  std::deque<Entry> entries;
  std::map<long, Track> tracks;  ///< ordered by id, so the problem is built in one order
  long next_id = 0;
};

FeatureBundle::FeatureBundle(const RectifiedStereo& stereo, const FeatureOdometryConfig& config,
                             const BundleWindowConfig& bundle, double gate_px)
    : stereo_(stereo), config_(config), bundle_(bundle), gate_px_(gate_px), state_(std::make_unique<State>()) {
  Require(config.window_size >= 2 && config.window_links >= 1,
          "bundle_adjustment: the window needs window_size >= 2 and window_links >= 1");
  Require(bundle.iterations >= 1 && bundle.huber_px > 0 && gate_px > 0,
          "bundle_adjustment: need iterations >= 1, huber_px > 0 and gate_px > 0");
}

FeatureBundle::~FeatureBundle() = default;

const Pose* FeatureBundle::RefinedPrevious() const {
  const auto& entries = state_->entries;
  return entries.size() >= 2 ? &entries[entries.size() - 2].T_world_camera : nullptr;
}

void FeatureBundle::Refine(const std::shared_ptr<const FeatureKeyframe>& current, size_t number,
                           FeatureOdometryFrame& frame, BundleWindowResult& result) {
  const FeatureOdometryConfig& c = config_;
  State& w = *state_;
  result = BundleWindowResult();
  std::vector<long> current_track(current->keypoints.size(), -1);
  // Newest frames first: a feature joins the track of its match in the most recent frame that has one.
  const size_t links = std::min(w.entries.size(), static_cast<size_t>(c.window_links));
  for (size_t l = 0; l < links; ++l) {
    State::Entry& e = w.entries[w.entries.size() - 1 - l];
    const FeatureKeyframe& k = *e.keyframe;
    for (const cv::DMatch& m : MatchPoints(current->descriptors, current->has_point, k.descriptors, k.has_point,
                                           c.ratio, c.max_descriptor_distance)) {
      const size_t ic = static_cast<size_t>(m.queryIdx), ie = static_cast<size_t>(m.trainIdx);
      if (current_track[ic] >= 0) continue;
      long id = e.track_of[ie];
      if (id >= 0 && w.tracks[id].observations.back().frame == number) continue;  // the track has this frame
      const Eigen::Vector3d X = id >= 0 ? w.tracks[id].point_world : e.T_world_camera * k.points[ie];
      const BundleObservation o = ObservationOf(*current, ic, stereo_);
      if (!Reprojects(X, frame.T_world_camera, o, stereo_, gate_px_)) continue;
      if (id < 0) {
        id = w.next_id++;
        State::Track& t = w.tracks[id];
        t.point_world = X;
        t.observations.push_back({e.frame, ObservationOf(k, ie, stereo_)});
        e.track_of[ie] = id;
      }
      w.tracks[id].observations.push_back({number, o});
      current_track[ic] = id;
    }
  }
  w.entries.push_back({number, frame.T_world_camera, current, std::move(current_track)});
  while (w.entries.size() > static_cast<size_t>(c.window_size)) {
    const State::Entry& old = w.entries.front();
    for (long id : old.track_of) {
      if (id < 0) continue;
      auto it = w.tracks.find(id);
      if (it == w.tracks.end()) continue;
      auto& obs = it->second.observations;
      obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const State::Observation& o) { return o.frame == old.frame; }),
                obs.end());
      if (obs.empty()) w.tracks.erase(it);
    }
    w.entries.pop_front();
  }
  if (w.entries.size() < 2) return;

  std::vector<Pose> poses;
  std::vector<size_t> frame_numbers;
  for (const State::Entry& e : w.entries) poses.push_back(e.T_world_camera), frame_numbers.push_back(e.frame);
  std::vector<BundleTrack> tracks;
  std::vector<long> ids;
  for (const auto& [id, t] : w.tracks) {
    size_t inliers = 0;
    for (const State::Observation& o : t.observations) inliers += o.observation.inlier ? 1 : 0;
    if (inliers < 2) continue;
    BundleTrack b;
    b.point_world = t.point_world;
    for (const State::Observation& o : t.observations) {
      BundleObservation ob = o.observation;
      ob.pose = static_cast<size_t>(std::lower_bound(frame_numbers.begin(), frame_numbers.end(), o.frame) -
                                    frame_numbers.begin());
      b.observations.push_back(ob);
    }
    tracks.push_back(std::move(b));
    ids.push_back(id);
  }
  result = AdjustBundleWindow(poses, tracks, stereo_.camera, stereo_.baseline, bundle_);
  for (size_t i = 0; i < poses.size(); ++i) w.entries[i].T_world_camera = poses[i];
  for (size_t k = 0; k < tracks.size(); ++k) {
    State::Track& t = w.tracks[ids[k]];
    t.point_world = tracks[k].point_world;
    for (size_t j = 0; j < t.observations.size(); ++j) t.observations[j].observation.inlier = tracks[k].observations[j].inlier;
  }
  frame.T_world_camera = poses.back();
  frame.window_constraints = result.observations;
  frame.window_cost = result.final_cost;
}

}  // namespace voxfuse::stereo::detail
