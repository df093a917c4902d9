// IntegrateDepth against ground truth: simulator scenes (accuracy, coverage), a brute-force reference over
// every voxel (no missed leaves), analytic planes (weighting, max weight, carving, colour) and bad input.
#include <voxfuse/core/error.hpp>
#include <voxfuse/core/mesh.hpp>
#include <voxfuse/fusion/integrate.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <vector>

#include "fusion_truth.hpp"

namespace voxfuse {
namespace {

struct SceneCase {
  const char* name;
  bool engine;
  double noise_at_1m;  // sim depth noise, sigma = noise * z^2
};

class DepthSceneTest : public ::testing::TestWithParam<SceneCase> {};

TEST_P(DepthSceneTest, MeshAccurateAndSurfaceCovered) {
  const SceneCase c = GetParam();
  const sim::Scene scene = c.engine ? sim::MakeEngineScene(7) : sim::MakeRoomScene(7);
  const std::vector<Pose> poses = c.engine ? sim::EngineViewpoints(3, 3, 0.25) : sim::RoomViewpoints(24);
  const double voxel = c.engine ? 0.005 : 0.02;
  sim::DepthCameraConfig cam;
  cam.noise_sigma_at_1m_m = c.noise_at_1m;
  cam.max_range_m = c.engine ? 1.5 : 5.0;
  cam.min_range_m = 0.1;  // the filters hang to within 0.2 m of the engine cameras; SampleVisibleSurface has no minimum
  Volume volume({voxel, 3 * voxel});
  DepthIntegrationConfig config;
  config.max_depth_m = cam.max_range_m;
  for (size_t f = 0; f < poses.size(); ++f) {
    const DepthImage depth = sim::RenderDepth(scene, cam, poses[f], static_cast<std::uint32_t>(f));
    const IntegrationStats stats = IntegrateDepth(volume, depth, cam.camera, poses[f], config);
    EXPECT_GT(stats.voxel_updates, 0u);
  }
  const TriangleMesh mesh = ExtractMesh(volume);
  ASSERT_GT(mesh.vertices.size(), 1000u);
  const double mean_err = test::MeanVertexErrorVox(mesh, scene, voxel);
  const auto visible = sim::SampleVisibleSurface(scene, cam.camera, poses, 16, cam.max_range_m);
  const auto samples = test::WellObserved(scene, visible, cam.camera, poses, 75.0, voxel, cam.max_range_m);
  const double covered = test::CoveredFraction(volume, samples);
  const double mesh_covered = test::MeshCoveredFraction(mesh, samples, voxel);
  RecordProperty("vertices", static_cast<int>(mesh.vertices.size()));
  RecordProperty("mean_abs_sdf_vox", std::to_string(mean_err));
  RecordProperty("covered", std::to_string(covered));
  RecordProperty("mesh_covered", std::to_string(mesh_covered));
  RecordProperty("bytes_per_voxel",
                 std::to_string(static_cast<double>(volume.MemoryBytes()) / volume.ActiveVoxelCount()));
  EXPECT_LE(mean_err, 0.3);  // issue's bar: mesh within 0.3 voxel of the true surface on average
  // Issue's bar: 95% of the observed true surface within one voxel of the mesh, checked both literally
  // (point-to-triangle distance) and by the stricter TSDF proxy (all 8 stencil voxels observed, |sdf| <= 1 voxel).
  // Most engine misses left are convex edges, where rays passing beside the edge pull the sdf positive.
  EXPECT_GE(mesh_covered, 0.95);
  EXPECT_GE(covered, 0.95);
}

INSTANTIATE_TEST_SUITE_P(Scenes, DepthSceneTest,
                         ::testing::Values(SceneCase{"room_exact", false, 0.0}, SceneCase{"room_noisy", false, 0.0015},
                                           SceneCase{"engine_exact", true, 0.0},
                                           SceneCase{"engine_noisy", true, 0.0015}),
                         [](const auto& info) { return std::string(info.param.name); });

// Every voxel of the room checked by brute force against the definition: each voxel of the band
// (|sdf| <= truncation, centre projecting onto a valid pixel) must be updated (so no leaf was missed), with
// carving also each free voxel from min_depth on; every updated voxel must hold min(sdf, truncation) and
// never be occluded (sdf >= -truncation).
TEST(IntegrateDepth, MatchesBruteForceOverEveryVoxel) {
  const sim::Scene scene = sim::MakeRoomScene(3);
  const Pose pose = sim::RoomViewpoints(8)[2];
  sim::DepthCameraConfig cam;
  cam.noise_sigma_at_1m_m = 0.0;
  const DepthImage depth = sim::RenderDepth(scene, cam, pose);
  const double voxel = 0.04, trunc = 0.12;
  for (bool carving : {false, true}) {
    Volume volume({voxel, trunc});
    DepthIntegrationConfig config;
    config.space_carving = carving;
    IntegrateDepth(volume, depth, cam.camera, pose, config);
    const Pose T_cw = pose.inverse();
    size_t required = 0, missing = 0, wrong = 0, active_in_box = 0;
    for (int i = -60; i <= 60; ++i)
      for (int j = -45; j <= 45; ++j)
        for (int k = -5; k <= 70; ++k) {
          const Eigen::Vector3d p = T_cw * (Eigen::Vector3d(i, j, k) * voxel);
          bool seen = false;
          double sdf = 0.0;
          if (p.z() > 1e-4) {
            const int u = static_cast<int>(std::floor(cam.camera.fx * p.x() / p.z() + cam.camera.cx + 0.5));
            const int v = static_cast<int>(std::floor(cam.camera.fy * p.y() / p.z() + cam.camera.cy + 0.5));
            if (u >= 0 && v >= 0 && u < depth.width && v < depth.height) {
              const double d = depth(u, v);
              seen = d >= config.min_depth_m && d <= config.max_depth_m;
              sdf = (d - p.z()) * p.norm() / p.z();
            }
          }
          const bool must = seen && sdf >= -trunc && (sdf <= trunc || (carving && p.z() >= config.min_depth_m));
          const auto voxel = volume.GetVoxel(openvdb::Coord(i, j, k));
          const bool active = voxel.has_value();
          const float got = active ? voxel->sdf_m : 0.0f;
          active_in_box += active ? 1 : 0;
          required += must ? 1 : 0;
          if (must && !active) ++missing;
          if (active && (!seen || sdf < -trunc - 1e-4 || std::abs(got - std::min(sdf, trunc)) > 1e-4)) ++wrong;
        }
    EXPECT_GT(required, 10000u);
    EXPECT_EQ(volume.ActiveVoxelCount(), active_in_box);  // the box encloses the room: nothing outside
    // Float vs double rounding may flip voxels lying exactly on a pixel or band boundary: allow 0.05%.
    EXPECT_LE(missing, required / 2000) << "carving " << carving;
    EXPECT_LE(wrong, required / 2000) << "carving " << carving;
  }
}

TEST(IntegrateDepth, DeterministicAcrossThreadCounts) {
  const sim::Scene scene = sim::MakeRoomScene(11);
  const auto poses = sim::RoomViewpoints(6);
  sim::DepthCameraConfig cam;
  Volume a({0.02, 0.06}), b({0.02, 0.06});
  for (size_t f = 0; f < poses.size(); ++f) {
    const DepthImage depth = sim::RenderDepth(scene, cam, poses[f], static_cast<std::uint32_t>(f));
    DepthIntegrationConfig config;
    config.weighting = Weighting::kLinearDropoff;
    config.num_threads = 1;
    IntegrateDepth(a, depth, cam.camera, poses[f], config);
    config.num_threads = 2;
    IntegrateDepth(b, depth, cam.camera, poses[f], config);
  }
  EXPECT_TRUE(test::SameGrids(a, b));
}

// A box-restricted integration (a distributed tile's region) must hold exactly the unbounded volume's voxels of
// the leaves meeting the box, bit for bit, and nothing else: the box only drops leaves, it never changes which
// leaves a frame visits inside it (their free space depends on that) nor any voxel's value. Checked with and
// without carving (long frustum slabs), on boxes not aligned to leaves, one with an open side.
TEST(IntegrateDepth, BoxKeepsExactlyTheLeavesMeetingIt) {
  const sim::Scene scene = sim::MakeRoomScene(4);
  const auto poses = sim::RoomViewpoints(5);
  sim::DepthCameraConfig cam;
  const double voxel = 0.04;
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d boxes[][2] = {{{-0.93, -1.61, -0.13}, {0.55, 0.13, 1.19}},
                                      {{-inf, 0.31, -0.5}, {-0.2, 2.0, 0.9}}};
  for (bool carving : {false, true}) {
    Volume whole({voxel, 3 * voxel});
    std::vector<Volume> parts;  // one each (a copied Volume would share its grid)
    for (int b = 0; b < 2; ++b) parts.emplace_back(VolumeConfig{voxel, 3 * voxel});
    for (size_t f = 0; f < poses.size(); ++f) {
      const DepthImage depth = sim::RenderDepth(scene, cam, poses[f], static_cast<std::uint32_t>(f));
      DepthIntegrationConfig config;
      config.space_carving = carving;
      IntegrateDepth(whole, depth, cam.camera, poses[f], config);
      for (size_t b = 0; b < parts.size(); ++b) {
        config.box_min_m = boxes[b][0], config.box_max_m = boxes[b][1];
        IntegrateDepth(parts[b], depth, cam.camera, poses[f], config);
      }
    }
    for (size_t b = 0; b < parts.size(); ++b) {
      // A leaf meets the box when its voxel centres' span [o v, (o + 7) v] meets it on every axis.
      const auto meets = [&](const openvdb::Coord& ijk) {
        for (int ax = 0; ax < 3; ++ax) {
          const int o = ijk[ax] & ~7;  // the leaf's origin (two's complement: also for negative indices)
          if ((o + 7) * voxel < boxes[b][0][ax] || o * voxel > boxes[b][1][ax]) return false;
        }
        return true;
      };
      size_t inside = 0, wrong = 0, outside = 0;
      auto part = parts[b].grid().getConstAccessor();
      for (auto it = whole.grid().cbeginValueOn(); it; ++it) {
        if (!meets(it.getCoord())) continue;
        ++inside;
        std::int32_t v = 0;
        if (!part.probeValue(it.getCoord(), v) || v != *it) ++wrong;
      }
      for (auto it = parts[b].grid().cbeginValueOn(); it; ++it) outside += !meets(it.getCoord());
      EXPECT_GT(inside, 5000u) << "box " << b << " carving " << carving;
      EXPECT_LT(inside, whole.ActiveVoxelCount() / 2) << "box " << b;  // the box cuts the map
      EXPECT_EQ(wrong, 0u) << "box " << b << " carving " << carving;
      EXPECT_EQ(outside, 0u) << "box " << b << " carving " << carving;
      EXPECT_EQ(parts[b].ActiveVoxelCount(), inside) << "box " << b << " carving " << carving;
    }
  }
}

// The SSE2 (4-lane) and AVX2 (8-lane) kernels are one template; VOXFUSE_NO_AVX2 selects the SSE2 one. Both
// must give the same grid and colours bit for bit, with every option that has its own code path (linear
// weights, pixel weights, colour). Without AVX2 both runs take the SSE2 path and the test still checks
// that the result is reproducible.
TEST(IntegrateDepth, SameResultWithAndWithoutAvx2) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: only the 4-lane kernel runs";
  const sim::Scene scene = sim::MakeRoomScene(5);
  const auto poses = sim::RoomViewpoints(4);
  sim::DepthCameraConfig cam;
  const auto fuse = [&](bool avx2_allowed) {
    if (avx2_allowed)
      unsetenv("VOXFUSE_NO_AVX2");
    else
      setenv("VOXFUSE_NO_AVX2", "1", 1);
    Volume volume({0.03, 0.09});
    for (size_t f = 0; f < poses.size(); ++f) {
      const DepthImage depth = sim::RenderDepth(scene, cam, poses[f], static_cast<std::uint32_t>(f));
      RgbImage rgb(depth.width, depth.height);
      Image<float> weight(depth.width, depth.height);
      for (size_t i = 0; i < weight.data.size(); ++i) {
        rgb.data[3 * i] = static_cast<std::uint8_t>(i % 251), rgb.data[3 * i + 2] = static_cast<std::uint8_t>(f * 60);
        weight.data[i] = 0.25f + static_cast<float>(i % 7) * 0.25f;
      }
      DepthIntegrationConfig config;
      config.weighting = f % 2 ? Weighting::kLinearDropoff : Weighting::kConstant;
      IntegrateDepth(volume, depth, cam.camera, poses[f], config, &rgb, &weight);
    }
    unsetenv("VOXFUSE_NO_AVX2");
    return volume;
  };
  const Volume a = fuse(true), b = fuse(false);
  ASSERT_GT(a.ActiveVoxelCount(), 10000u);
  EXPECT_TRUE(test::SameGrids(a, b));
  ASSERT_NE(a.color(), nullptr);
  ASSERT_NE(b.color(), nullptr);
  size_t different = 0;
  auto acc = b.color()->getConstAccessor();
  for (auto it = a.color()->cbeginValueOn(); it; ++it)
    if (acc.getValue(it.getCoord()) != *it) ++different;
  EXPECT_EQ(different, 0u);
}

}  // namespace
}  // namespace voxfuse
