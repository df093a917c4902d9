// Scenes: engine part pose randomisation and visibility, the part's lack of symmetry, room viewpoints
// (small smooth steps, clearance, well-conditioned views) and terrain heights against ray casts.
#include <voxfuse/sim/sensors.hpp>
#include <voxfuse/core/error.hpp>
#include <voxfuse/sim/shapes.hpp>

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>

namespace voxfuse::sim {
namespace {

using Eigen::Vector3d;

double AngleDeg(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI; }

TEST(EngineScene, PartPoseIsRandomisedWithinBoundsAndReproducible) {
  const EngineSceneConfig config;
  const Pose nominal = EngineNominalPartPose();
  std::vector<Pose> poses;
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const Scene scene = MakeEngineScene(seed, config);
    ASSERT_EQ(scene.parts.size(), 1u);
    EXPECT_EQ(scene.parts[0].name, "oil_filter_triplet");
    const Pose& T = scene.parts[0].T_world_part;
    const Vector3d delta = T.translation() - nominal.translation();
    EXPECT_LE(delta.cwiseAbs().maxCoeff(), config.max_part_offset_m + 1e-12) << "seed " << seed;
    EXPECT_LE(AngleDeg(nominal.linear().transpose() * T.linear()), config.max_part_rotation_deg + 1e-9);
    // The same seed gives the same scene.
    EXPECT_TRUE(MakeEngineScene(seed, config).parts[0].T_world_part.isApprox(T, 0.0));
    for (const Pose& other : poses) EXPECT_GT((other.translation() - T.translation()).norm(), 1e-3);
    poses.push_back(T);
  }
}

// Surface points of the part in its own frame, from cameras all round it.
std::vector<Vector3d> TripletSurface() {
  const Scene part = MakeOilFilterTriplet();
  PinholeCamera cam{80, 60, 60.0, 60.0, 39.5, 29.5};
  std::vector<Pose> views;
  for (int i = 0; i < 12; ++i) {
    const double az = i * M_PI / 6.0, el = (i % 3 - 1) * 0.6;
    const Vector3d eye = 0.8 * Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)) +
                         Vector3d(0.04, 0.0, -0.08);
    const Vector3d z = (Vector3d(0.04, 0.0, -0.08) - eye).normalized();
    const Vector3d x = z.unitOrthogonal(), y = z.cross(x);
    Pose T = Pose::Identity();
    T.linear() << x, y, z;
    T.translation() = eye;
    views.push_back(T);
  }
  return SampleVisibleSurface(part, cam, views, 1, 3.0);
}

TEST(EngineScene, TripletHasNoRotationalSymmetry) {
  const Scene part = MakeOilFilterTriplet();
  const std::vector<Vector3d> surface = TripletSurface();
  ASSERT_GT(surface.size(), 2000u);
  Vector3d centroid = Vector3d::Zero();
  for (const auto& p : surface) centroid += p / surface.size();
  // Candidate symmetries of a three-cylinder part: half turns about x, y, z and third turns about z,
  // through the centroid. Each must move the surface visibly off itself (mean |sdf| > 1 cm).
  const std::vector<Eigen::AngleAxisd> candidates = {{M_PI, Vector3d::UnitX()},
                                                     {M_PI, Vector3d::UnitY()},
                                                     {M_PI, Vector3d::UnitZ()},
                                                     {2.0 * M_PI / 3.0, Vector3d::UnitZ()},
                                                     {-2.0 * M_PI / 3.0, Vector3d::UnitZ()}};
  for (const auto& r : candidates) {
    double sum = 0.0;
    for (const auto& p : surface) sum += std::abs(part.SignedDistance(centroid + r * (p - centroid)));
    EXPECT_GT(sum / surface.size(), 0.01) << "angle " << r.angle() << " about " << r.axis().transpose();
  }
  double identity = 0.0;  // the check itself: the unmoved surface has |sdf| ~ 0
  for (const auto& p : surface) identity += std::abs(part.SignedDistance(p));
  EXPECT_LT(identity / surface.size(), 1e-9);
}

TEST(EngineScene, TripletIsNotBuriedInTheEngine) {
  const std::vector<Vector3d> surface = TripletSurface();
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const Scene scene = MakeEngineScene(seed);
    const Pose& T = scene.parts[0].T_world_part;
    int buried = 0;
    for (const auto& p : surface) buried += scene.SignedDistance(T * p) < -1e-3;
    // Touching the underside puts points on the surface (sdf 0), never 1 mm inside another shape.
    EXPECT_EQ(buried, 0) << "seed " << seed;
  }
}

TEST(EngineScene, FiltersAreVisibleFromTheViewpointsOverTheRandomisationRange) {
  PinholeCamera cam;  // 640 x 480, f = 525
  const std::vector<Pose> views = EngineViewpoints();
  ASSERT_EQ(views.size(), 9u);
  const Scene part = MakeOilFilterTriplet();
  constexpr int kStride = 8;
  const double rays_per_view = (640 / kStride) * (480 / kStride);
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const Scene scene = MakeEngineScene(seed);
    const Pose T_part_world = scene.parts[0].T_world_part.inverse();
    int on_part_total = 0, views_seeing = 0;
    double near = 1e9, far = 0.0;
    for (const Pose& view : views) {
      int on_part = 0;
      for (const Vector3d& p : SampleVisibleSurface(scene, cam, {view}, kStride, 5.0)) {
        if (std::abs(part.SignedDistance(T_part_world * p)) < 0.01) {
          ++on_part;
          const double d = (view.inverse() * p).z();
          near = std::min(near, d);
          far = std::max(far, d);
        }
      }
      views_seeing += on_part > 0.03 * rays_per_view;
      on_part_total += on_part;
    }
    // Over the nine views at least 6 % of all pixels land on the triplet (the part's 0.46 x 0.19 m footprint
    // covers ~14 % of a view at 0.75 m), and at least five views see it on more than 3 % of their pixels.
    EXPECT_GT(on_part_total, 0.06 * 9 * rays_per_view) << "seed " << seed;
    EXPECT_GE(views_seeing, 5) << "seed " << seed;
    EXPECT_GT(near, 0.4);
    EXPECT_LT(far, 1.1);
  }
}

// Normals of the scene by central differences of the SDF.
Vector3d Normal(const Scene& scene, const Vector3d& p) {
  const double h = 1e-5;
  Vector3d g;
  for (int i = 0; i < 3; ++i) {
    Vector3d e = Vector3d::Zero();
    e[i] = h;
    g[i] = scene.SignedDistance(p + e) - scene.SignedDistance(p - e);
  }
  return g.normalized();
}

TEST(RoomScene, ViewpointsMoveSmoothlyAndSeeWellConditionedStructure) {
  const std::vector<Pose> poses = RoomViewpoints(240);  // more than one full loop
  ASSERT_EQ(poses.size(), 240u);
  for (size_t i = 1; i < poses.size(); ++i) {
    const Pose step = poses[i - 1].inverse() * poses[i];
    EXPECT_GT(step.translation().norm(), 0.015);
    EXPECT_LT(step.translation().norm(), 0.035);
    EXPECT_GT(AngleDeg(step.linear()), 0.5);
    EXPECT_LT(AngleDeg(step.linear()), 2.5);
  }
  PinholeCamera cam;
  for (std::uint32_t seed : {0u, 1u, 2u}) {
    const Scene room = MakeRoomScene(seed);
    for (size_t i = 0; i < poses.size(); ++i) {
      EXPECT_GT(room.SignedDistance(poses[i].translation()), 0.4) << "seed " << seed << " view " << i;
    }
    for (size_t i = 0; i < poses.size(); i += 8) {
      const std::vector<Vector3d> hits = SampleVisibleSurface(room, cam, {poses[i]}, 16, 5.0);
      EXPECT_GT(hits.size(), 0.9 * 40 * 30);  // nearly every pixel sees structure within 5 m
      // Point-to-plane tracking is well conditioned in translation when the normals span 3D.
      Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
      for (const Vector3d& p : hits) {
        const Vector3d n = Normal(room, p);
        N += n * n.transpose() / static_cast<double>(hits.size());
      }
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(N).eigenvalues()(0), 0.05)
          << "seed " << seed << " view " << i;
    }
  }
}

TEST(RoomScene, SeedsVaryTheFurniture) {
  const Vector3d probe(1.75, 1.1, 0.2);  // near the cabinet's jittered edge
  EXPECT_NE(MakeRoomScene(1).SignedDistance(probe), MakeRoomScene(2).SignedDistance(probe));
  EXPECT_EQ(MakeRoomScene(1).SignedDistance(probe), MakeRoomScene(1).SignedDistance(probe));
}

TEST(TerrainScene, HeightMatchesLidarRays) {
  const Scene terrain = MakeTerrainScene(7);
  LidarConfig config;
  config.beams = 16;
  config.azimuth_steps = 512;
  config.noise_sigma_m = 0.0;
  const double h0 = TerrainHeight(terrain, 0.0, 0.0);
  const Pose T_world_sensor(Eigen::Translation3d(0.0, 0.0, h0 + 1.8));
  const PointCloud cloud = ScanLidar(terrain, config, T_world_sensor);
  ASSERT_GT(cloud.size(), 4000u);
  const double wall_face_x = TerrainSceneConfig{}.wall_x_m - 0.15;  // the face towards the sensor
  int on_top = 0, on_wall_face = 0;
  for (const Vector3d& p_sensor : cloud.points) {
    const Vector3d p = T_world_sensor * p_sensor;
    EXPECT_LT(std::abs(terrain.SignedDistance(p)), 1e-6);
    const double h = TerrainHeight(terrain, p.x(), p.y());
    // Nothing seen is above the top surface. Hits on the wall's vertical faces sit exactly on the face plane,
    // where a vertical ray may fall either side by rounding: take the top within 1 um round the point.
    double h_max = h;
    for (double dx : {-1e-6, 1e-6}) h_max = std::max(h_max, TerrainHeight(terrain, p.x() + dx, p.y()));
    EXPECT_LE(p.z(), h_max + 1e-9);
    if (std::abs(p.z() - h) < 1e-6) {
      ++on_top;
    } else if (std::abs(p.x() - wall_face_x) < 1e-9) {
      ++on_wall_face;
    }
  }
  // Everything else is a rock's flank below its crest: a few percent at most.
  EXPECT_GT(on_top + on_wall_face, 0.97 * cloud.size()) << on_top << " on top, " << on_wall_face << " on the wall";
  EXPECT_GT(on_wall_face, 100);  // the wall 8 m ahead is seen
}

TEST(TerrainScene, HeightIsOnTheSurfaceAndTheWallStandsOut) {
  const TerrainSceneConfig config;
  const Scene terrain = MakeTerrainScene(3, config);
  for (double x = -19.0; x <= 19.0; x += 1.9) {
    for (double y = -19.0; y <= 19.0; y += 2.3) {
      const double h = TerrainHeight(terrain, x, y);
      EXPECT_LT(std::abs(terrain.SignedDistance({x, y, h})), 1e-9);
      EXPECT_GT(terrain.SignedDistance({x, y, h + 0.01}), 0.0);
      EXPECT_LT(terrain.SignedDistance({x, y, h - 0.01}), 0.0);
    }
  }
  // Across the wall the top jumps by at least its height.
  for (double y : {-10.0, 0.0, 7.0}) {
    const double on_wall = TerrainHeight(terrain, config.wall_x_m, y);
    const double beside = TerrainHeight(terrain, config.wall_x_m + 0.3, y);
    EXPECT_GT(on_wall - beside, config.wall_height_m - 1e-9);
  }
  EXPECT_THROW(TerrainHeight(terrain, 50.0, 0.0), Error);
  EXPECT_NE(TerrainHeight(MakeTerrainScene(4), 3.0, 3.0), TerrainHeight(terrain, 3.0, 3.0));
}

}  // namespace
}  // namespace voxfuse::sim
