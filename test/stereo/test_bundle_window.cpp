// AdjustmentFromStereo's bundle adjustment (stereo/mapping/bundle_window.hpp, private to stereo_mapping) on a
// synthetic KITTI-like window: exact recovery from noise-free observations, recovery within the Cramer-Rao
// bound (the linearised covariance sigma^2 (J^T J)^-1 of the same problem) from noisy ones, wrong observations
// rejected, and identical results run to run.
#include "bundle_window.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <random>

namespace voxfuse::stereo {
namespace {

const PinholeCamera kCamera = {1241, 376, 718.856, 718.856, 607.19, 185.22};  // KITTI 01's rectified left
constexpr double kBaseline = 0.537;                                          // [m]

Pose MakePose(double yaw_deg, const Eigen::Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = t;
  return T;
}

/// Small right perturbation of a camera-to-world pose: T exp(delta), delta = (rotation vector, translation).
Pose Perturbed(const Pose& T, const Eigen::Matrix<double, 6, 1>& delta) {
  Pose D = Pose::Identity();
  const Eigen::Vector3d w = delta.head<3>();
  if (w.norm() > 0) D.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  D.translation() = delta.tail<3>();
  return T * D;
}

/// The delta (to first order) with estimate = truth exp(delta).
Eigen::Matrix<double, 6, 1> ErrorOf(const Pose& truth, const Pose& estimate) {
  const Pose E = truth.inverse() * estimate;
  const Eigen::AngleAxisd aa(E.rotation());
  Eigen::Matrix<double, 6, 1> e;
  e << aa.angle() * aa.axis(), E.translation();
  return e;
}

/// (u, v, u_right) of world point X from camera-to-world pose T.
Eigen::Vector3d Project(const Pose& T, const Eigen::Vector3d& X) {
  const Eigen::Vector3d p = T.inverse() * X;
  return {kCamera.fx * p.x() / p.z() + kCamera.cx, kCamera.fy * p.y() / p.z() + kCamera.cy,
          kCamera.fx * (p.x() - kBaseline) / p.z() + kCamera.cx};
}

bool Visible(const Pose& T, const Eigen::Vector3d& X) {
  if (!((T.inverse() * X).z() > 1.0)) return false;
  const Eigen::Vector3d m = Project(T, X);
  return m.x() >= 0 && m.x() < kCamera.width && m.z() >= 0 && m.y() >= 0 && m.y() < kCamera.height;
}

struct Scene {
  std::vector<Pose> truth;
  std::vector<Eigen::Vector3d> points;
  std::vector<BundleTrack> tracks;  ///< observations with noise, points started from frame 0's triangulation
};

/// 5 poses 1 m apart turning 1.5 deg each (a car); 150 points 5-30 m ahead; pixel noise sigma on u, v and
/// u_right of every observation.
Scene MakeScene(double sigma, unsigned seed) {
  Scene s;
  for (int i = 0; i < 5; ++i) s.truth.push_back(MakePose(1.5 * i, Eigen::Vector3d(0.03 * i, 0.01 * i, 1.0 * i)));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-12, 12), y(-3, 2), z(5, 30);
  std::normal_distribution<double> noise(0.0, sigma);
  while (s.points.size() < 150) {
    const Eigen::Vector3d X(x(rng), y(rng), z(rng));
    BundleTrack t;
    for (size_t i = 0; i < s.truth.size(); ++i) {
      if (!Visible(s.truth[i], X)) continue;
      const Eigen::Vector3d m = Project(s.truth[i], X);
      BundleObservation o;
      o.pose = i;
      o.u = m.x() + noise(rng), o.v = m.y() + noise(rng), o.u_right = m.z() + noise(rng);
      t.observations.push_back(o);
    }
    if (t.observations.size() < 3 || t.observations.front().pose != 0) continue;
    // start: the first observation triangulated (as the pipeline starts a track from its stereo point)
    const BundleObservation& f = t.observations.front();
    const double depth = kCamera.fx * kBaseline / (f.u - f.u_right);
    if (!(depth > 0 && depth < 200)) continue;
    t.point_world = s.truth[0] * Eigen::Vector3d((f.u - kCamera.cx) * depth / kCamera.fx,
                                                 (f.v - kCamera.cy) * depth / kCamera.fy, depth);
    s.points.push_back(X);
    s.tracks.push_back(t);
  }
  return s;
}

/// The poses the solver starts from: each but the anchor 0.8 deg and 6 cm off (a poor PnP chain).
std::vector<Pose> Start(const std::vector<Pose>& truth) {
  std::vector<Pose> poses = truth;
  for (size_t i = 1; i < poses.size(); ++i) {
    Eigen::Matrix<double, 6, 1> d;
    d << 0.008, -0.01, 0.006, 0.04, -0.03, 0.03;
    poses[i] = Perturbed(poses[i], d * (i % 2 ? 1.0 : -1.0));
  }
  return poses;
}

/// The per-pose 6x6 covariance blocks of sigma^2 (J^T J)^-1 at the truth (poses 1.. and all points free, the
/// residuals those of AdjustBundleWindow without a robust loss), by central differences.
std::vector<Eigen::Matrix<double, 6, 6>> PoseCovariances(const Scene& s, double sigma) {
  const size_t F = s.truth.size(), N = s.points.size();
  const int P = static_cast<int>(6 * (F - 1) + 3 * N);
  size_t rows = 0;
  for (const BundleTrack& t : s.tracks) rows += 3 * t.observations.size();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<int>(rows), P);
  constexpr double h = 1e-6;
  int row = 0;
  for (size_t k = 0; k < N; ++k)
    for (const BundleObservation& o : s.tracks[k].observations) {
      if (o.pose > 0) {
        for (int j = 0; j < 6; ++j) {
          Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
          d(j) = h;
          const Eigen::Vector3d diff =
              Project(Perturbed(s.truth[o.pose], d), s.points[k]) - Project(Perturbed(s.truth[o.pose], -d), s.points[k]);
          J.block<3, 1>(row, static_cast<int>(6 * (o.pose - 1)) + j) = diff / (2 * h);
        }
      }
      for (int j = 0; j < 3; ++j) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        d(j) = h;
        const Eigen::Vector3d diff = Project(s.truth[o.pose], s.points[k] + d) - Project(s.truth[o.pose], s.points[k] - d);
        J.block<3, 1>(row, static_cast<int>(6 * (F - 1) + 3 * k) + j) = diff / (2 * h);
      }
      row += 3;
    }
  const Eigen::MatrixXd covariance = sigma * sigma * (J.transpose() * J).inverse();
  std::vector<Eigen::Matrix<double, 6, 6>> blocks(F, Eigen::Matrix<double, 6, 6>::Zero());
  for (size_t i = 1; i < F; ++i) blocks[i] = covariance.block<6, 6>(static_cast<int>(6 * (i - 1)), static_cast<int>(6 * (i - 1)));
  return blocks;
}

TEST(BundleWindow, RecoversPosesAndPointsFromExactObservations) {
  Scene s = MakeScene(0.0, 3);
  std::vector<Pose> poses = Start(s.truth);
  for (BundleTrack& t : s.tracks) t.point_world += Eigen::Vector3d(0.05, -0.05, 0.1);  // points off too
  BundleWindowConfig config;
  config.iterations = 30;
  const BundleWindowResult r = AdjustBundleWindow(poses, s.tracks, kCamera, kBaseline, config);
  EXPECT_EQ(r.rejected, 0u);
  EXPECT_EQ(r.points, s.tracks.size());
  EXPECT_LT(r.final_cost, 1e-12);
  EXPECT_TRUE(poses[0].isApprox(s.truth[0], 1e-15));  // the anchor
  for (size_t i = 1; i < poses.size(); ++i) EXPECT_LT(ErrorOf(s.truth[i], poses[i]).norm(), 1e-7) << "pose " << i;
  for (size_t k = 0; k < s.points.size(); ++k) EXPECT_LT((s.tracks[k].point_world - s.points[k]).norm(), 1e-5);
}

// With 0.5 px noise (ORB's level-0 scatter) the least-squares estimate's error e of each pose follows N(0, Sigma),
// Sigma the Cramer-Rao covariance of this problem; e^T Sigma^-1 e is chi2 with 6 degrees of freedom, below 22.46
// with 99.9 %. Huber is set wide (10 px: never reached by Gaussian 0.5 px residuals) so the estimator is least
// squares, whose covariance that is. The start is 15-30 sigma off, so a solver stopping early fails.
TEST(BundleWindow, NoisyPosesWithinTheCramerRaoBound) {
  constexpr double kSigma = 0.5;
  Scene s = MakeScene(kSigma, 11);
  std::vector<Pose> poses = Start(s.truth);
  const auto covariances = PoseCovariances(s, kSigma);
  BundleWindowConfig config;
  config.huber_px = 10.0;
  config.outlier_px = 0.0;
  config.iterations = 10;
  const BundleWindowResult r = AdjustBundleWindow(poses, s.tracks, kCamera, kBaseline, config);
  EXPECT_GT(r.observations, 400u);
  for (size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Matrix<double, 6, 1> e = ErrorOf(s.truth[i], poses[i]);
    const double m2 = e.dot(covariances[i].ldlt().solve(e));
    EXPECT_LT(m2, 22.46) << "pose " << i << " error " << e.transpose();
    const Eigen::Matrix<double, 6, 1> start = ErrorOf(s.truth[i], Start(s.truth)[i]);
    EXPECT_GT(start.dot(covariances[i].ldlt().solve(start)), 100 * 22.46) << "the start is already within the bound";
  }
}

// Every tenth track's last observation moved 15-25 px (wrong matches that passed the gate): the first round's residuals
// single them out (an inlier's stacked residual exceeds 3 px = 6 sigma with probability ~1e-7, chi2(3) > 36), and
// the second round, without them, is back within the bound (twice the chi2 quantile: Huber at 2 sigma of the
// residual's norm costs less than half of least squares' efficiency on Gaussian residuals).
TEST(BundleWindow, WrongObservationsAreRejected) {
  constexpr double kSigma = 0.5;
  Scene s = MakeScene(kSigma, 5);
  const auto covariances = PoseCovariances(s, kSigma);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> shift(15, 25);
  std::vector<std::pair<size_t, size_t>> wrong;
  for (size_t k = 0; k < s.tracks.size(); k += 10) {
    auto& obs = s.tracks[k].observations;
    const size_t j = obs.size() - 1;  // a later frame's observation: the track's start stays right
    const double d = shift(rng);  // a wrong match further along the row, at the same disparity
    obs[j].u += d, obs[j].u_right += d;
    wrong.emplace_back(k, j);
  }
  std::vector<Pose> poses = Start(s.truth);
  const BundleWindowResult r = AdjustBundleWindow(poses, s.tracks, kCamera, kBaseline);
  for (const auto& [k, j] : wrong) EXPECT_FALSE(s.tracks[k].observations[j].inlier) << "track " << k;
  // The first round's compromise point of a corrupted track can push its other observations past the gate too
  // (a 3-observation track cannot tell which one is wrong), but a clean track keeps every observation.
  EXPECT_GE(r.rejected, wrong.size());
  EXPECT_LT(r.rejected, 2 * wrong.size());
  for (size_t k = 0; k < s.tracks.size(); ++k)
    for (const BundleObservation& o : s.tracks[k].observations)
      if (k % 10 != 0) {
        EXPECT_TRUE(o.inlier) << "clean track " << k << " lost an observation";
      }
  for (size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Matrix<double, 6, 1> e = ErrorOf(s.truth[i], poses[i]);
    EXPECT_LT(e.dot(covariances[i].ldlt().solve(e)), 2 * 22.46) << "pose " << i << " error " << e.transpose();
  }
}

TEST(BundleWindow, IdenticalResultsRunToRun) {
  const Scene s = MakeScene(0.5, 21);
  std::vector<Pose> a = Start(s.truth), b = a;
  std::vector<BundleTrack> ta = s.tracks, tb = s.tracks;
  AdjustBundleWindow(a, ta, kCamera, kBaseline);
  AdjustBundleWindow(b, tb, kCamera, kBaseline);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].matrix() == b[i].matrix()) << "pose " << i;
  for (size_t k = 0; k < ta.size(); ++k) EXPECT_TRUE(ta[k].point_world == tb[k].point_world) << "point " << k;
}

TEST(BundleWindow, NothingToAdjustLeavesThePoses) {
  Scene s = MakeScene(0.5, 2);
  for (BundleTrack& t : s.tracks) t.observations.resize(1);  // every point seen once: no constraint on a pose
  std::vector<Pose> poses = Start(s.truth);
  const std::vector<Pose> before = poses;
  const BundleWindowResult r = AdjustBundleWindow(poses, s.tracks, kCamera, kBaseline);
  EXPECT_EQ(r.observations, 0u);
  for (size_t i = 0; i < poses.size(); ++i) EXPECT_TRUE(poses[i].matrix() == before[i].matrix());
}

}  // namespace
}  // namespace voxfuse::stereo
