// EvictBeyondRadius: leaves within the radius are kept bit-identical, leaves entirely beyond it are gone (colour
// too), the freed internal nodes really return memory, and bad parameters are named.
#include <voxfuse/core/error.hpp>
#include <voxfuse/fusion/bounded_map.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/sim/scene.hpp>
#include <voxfuse/sim/sensors.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

namespace voxfuse {
namespace {

constexpr double kVoxel = 0.1;

/// A volume with a few voxels (random distance, weight, colour) in every leaf of a lattice spanning about
/// 100 x 19 x 3 m, so it covers several of OpenVDB's 12.8 m internal nodes along each axis.
Volume LatticeVolume() {
  VolumeConfig vc;
  vc.voxel_size_m = kVoxel;
  vc.truncation_m = 3 * kVoxel;
  Volume volume(vc);
  volume.EnableColor();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> offset(0, 7);
  std::uniform_real_distribution<float> sdf(-0.3f, 0.3f), weight(1.0f, 50.0f), rgb(0.0f, 1.0f);
  for (int i = -64; i < 64; i += 1)
    for (int j = -12; j < 12; j += 1)
      for (int k = -2; k < 2; k += 1) {
        if ((i + 2 * j + 3 * k) % 3 != 0) continue;  // holes, so some internal nodes hold fewer leaves
        for (int n = 0; n < 3; ++n) {
          const openvdb::Coord ijk(8 * i + offset(rng), 8 * j + offset(rng), 8 * k + offset(rng));
          volume.SetVoxel(ijk, sdf(rng), weight(rng));
          volume.color()->tree().setValue(ijk, openvdb::Vec3f(rgb(rng), rgb(rng), rgb(rng)));
        }
      }
  return volume;
}

/// World box of a leaf, voxel extents included, computed independently of the implementation's index maths.
Eigen::AlignedBox3d LeafBoxWorld(const openvdb::Coord& origin) {
  const Eigen::Vector3d lo(origin.x(), origin.y(), origin.z());
  return Eigen::AlignedBox3d((lo - Eigen::Vector3d::Constant(0.5)) * kVoxel,
                             (lo + Eigen::Vector3d::Constant(7.5)) * kVoxel);
}

template <typename LeafT>
bool SameLeaf(const LeafT& a, const LeafT& b) {
  if (a.getValueMask() != b.getValueMask()) return false;
  for (openvdb::Index n = 0; n < LeafT::SIZE; ++n)
    if (!(a.getValue(n) == b.getValue(n))) return false;
  return true;
}

TEST(BoundedMap, KeepsLeavesWithinTheRadiusBitIdenticalAndDeletesTheRest) {
  Volume volume = LatticeVolume();
  const Volume::Grid::Ptr reference = volume.grid().deepCopy();
  const openvdb::Vec3fGrid::Ptr reference_color = volume.color()->deepCopy();
  const Eigen::Vector3d sensor(1.37, -0.73, 0.21);
  BoundedMapConfig config;
  config.radius_m = 12.5;
  const EvictionStats stats = EvictBeyondRadius(volume, sensor, config);

  size_t kept = 0, evicted = 0, evicted_voxels = 0, straddling = 0;
  for (auto leaf = reference->tree().cbeginLeaf(); leaf; ++leaf) {
    const Eigen::AlignedBox3d box = LeafBoxWorld(leaf->origin());
    const auto* now = volume.grid().tree().probeConstLeaf(leaf->origin());
    const auto* color_before = reference_color->tree().probeConstLeaf(leaf->origin());
    const auto* color_now = volume.color()->tree().probeConstLeaf(leaf->origin());
    ASSERT_NE(color_before, nullptr);
    if (box.exteriorDistance(sensor) > config.radius_m) {
      ++evicted;
      evicted_voxels += leaf->onVoxelCount();
      EXPECT_EQ(now, nullptr) << "leaf at " << leaf->origin() << " beyond the radius was kept";
      EXPECT_EQ(color_now, nullptr) << "colour leaf at " << leaf->origin() << " beyond the radius was kept";
    } else {
      ++kept;
      if ((box.center() - sensor).norm() > config.radius_m) ++straddling;
      ASSERT_NE(now, nullptr) << "leaf at " << leaf->origin() << " within the radius was deleted";
      ASSERT_NE(color_now, nullptr) << "colour leaf at " << leaf->origin() << " within the radius was deleted";
      EXPECT_TRUE(SameLeaf(*leaf, *now)) << "leaf at " << leaf->origin() << " changed";
      EXPECT_TRUE(SameLeaf(*color_before, *color_now)) << "colour leaf at " << leaf->origin() << " changed";
    }
  }
  // Both kinds and leaves crossing the sphere (centre outside, box partly inside: kept) are exercised.
  EXPECT_GT(kept, 100u);
  EXPECT_GT(evicted, 1000u);
  EXPECT_GT(straddling, 10u);
  EXPECT_EQ(stats.leaves_evicted, evicted);
  EXPECT_EQ(stats.color_leaves_evicted, evicted);
  EXPECT_EQ(stats.voxels_evicted, evicted_voxels);
  EXPECT_EQ(stats.leaves_kept, kept);
  EXPECT_EQ(volume.LeafCount(), kept);
  EXPECT_EQ(volume.color()->tree().leafCount(), kept);
  EXPECT_GT(stats.nodes_evicted, 0u);

  // The tree stays usable (no stale cached nodes): evicted space reads as unobserved and accepts new voxels.
  const openvdb::Coord far(8 * 60, 0, 0);
  EXPECT_FALSE(volume.GetVoxel(far).has_value());
  volume.SetVoxel(far, 0.05f, 2.0f);
  ASSERT_TRUE(volume.GetVoxel(far).has_value());
  EXPECT_NEAR(volume.GetVoxel(far)->sdf_m, 0.05f, volume.codec().sdf_step_m());

  // A second eviction at the same place finds nothing more to do but the voxel just added.
  const EvictionStats again = EvictBeyondRadius(volume, sensor, config);
  EXPECT_EQ(again.leaves_evicted, 1u);
  EXPECT_EQ(again.voxels_evicted, 1u);
  EXPECT_EQ(again.leaves_kept, kept);
}

// Memory really drops: the evicted volume takes exactly the bytes of a volume built from the kept voxels alone,
// so no emptied internal node (4096 or 32768 entries each) or root entry is left behind.
TEST(BoundedMap, MemoryDropsToThatOfTheKeptVoxelsAlone) {
  Volume volume = LatticeVolume();
  const size_t before = volume.MemoryBytes();
  const Eigen::Vector3d sensor(-30.0, 5.0, 0.0);
  BoundedMapConfig config;
  config.radius_m = 6.0;
  EvictBeyondRadius(volume, sensor, config);

  Volume rebuilt(volume.config());
  rebuilt.EnableColor();
  for (auto voxel = volume.grid().cbeginValueOn(); voxel; ++voxel) {
    const VoxelValue v = *volume.GetVoxel(voxel.getCoord());
    rebuilt.SetVoxel(voxel.getCoord(), v.sdf_m, v.weight);
    rebuilt.color()->tree().setValue(voxel.getCoord(), volume.color()->tree().getValue(voxel.getCoord()));
  }
  ASSERT_EQ(rebuilt.ActiveVoxelCount(), volume.ActiveVoxelCount());
  EXPECT_EQ(volume.MemoryBytes(), rebuilt.MemoryBytes());
  // About 1/20 of the leaves are kept; the internal nodes of the 4 (of 8) top-level octants the sphere reaches
  // stay, so the memory falls less than the leaf count.
  EXPECT_LT(volume.MemoryBytes(), before / 4) << "before " << before << " B, after " << volume.MemoryBytes();

  // A node the sphere reaches whose leaves all lie beyond it is freed as well (with its parent): one leaf at the
  // far corner of a 128^3-voxel node, the sensor just outside the node's near corner.
  Volume corner(volume.config());
  corner.SetVoxel(openvdb::Coord(127, 127, 127), 0.0f, 1.0f);
  const size_t one_leaf = corner.MemoryBytes();
  config.radius_m = 2.0;
  const EvictionStats freed = EvictBeyondRadius(corner, Eigen::Vector3d(-0.1, -0.1, -0.1), config);
  EXPECT_EQ(freed.leaves_evicted, 1u);
  EXPECT_EQ(freed.nodes_evicted, 2u);  // the 128^3 node and its 4096^3 parent
  EXPECT_EQ(corner.MemoryBytes(), Volume(volume.config()).MemoryBytes());
  EXPECT_LT(corner.MemoryBytes(), one_leaf);

  // Evicting everything leaves the memory of an empty volume.
  config.radius_m = 1.0;
  const EvictionStats all = EvictBeyondRadius(volume, Eigen::Vector3d(0.0, 0.0, 500.0), config);
  EXPECT_EQ(all.leaves_kept, 0u);
  EXPECT_TRUE(volume.empty());
  Volume empty(volume.config());
  empty.EnableColor();
  EXPECT_EQ(volume.MemoryBytes(), empty.MemoryBytes());
}

// On a fused map (lidar scans along a terrain path), eviction around the last pose drops what lies behind and
// fusion carries on into the pruned tree; what stays within reach of the sensor is the same as without eviction.
TEST(BoundedMap, FusedTerrainMapShrinksAndFusionContinues) {
  const sim::Scene terrain = sim::MakeTerrainScene(3);
  sim::LidarConfig lidar;
  lidar.beams = 16;
  lidar.azimuth_steps = 360;
  lidar.max_range_m = 15.0;
  lidar.noise_sigma_m = 0.0;
  lidar.num_threads = 1;
  ScanIntegrationConfig sc;
  sc.max_range_m = 15.0;
  VolumeConfig vc;
  vc.voxel_size_m = 0.2;
  vc.truncation_m = 0.6;
  Volume bounded(vc), unbounded(vc);
  BoundedMapConfig config;
  // A scan updates voxels within range + truncation + one voxel diagonal (15.95 m) of its pose, so it only
  // touches leaves within the radius; on a straight path a leaf once beyond it stays beyond.
  config.radius_m = 17.0;
  std::vector<Pose> poses;
  for (int i = 0; i < 12; ++i) {
    Pose T = Pose::Identity();
    const double x = -16.0 + 3.0 * i;
    T.translation() = Eigen::Vector3d(x, 0.0, 4.0);  // above every hill: a straight path
    poses.push_back(T);
  }
  for (size_t i = 0; i < poses.size(); ++i) {
    const PointCloud scan = sim::ScanLidar(terrain, lidar, poses[i], static_cast<std::uint32_t>(i));
    IntegrateScan(bounded, scan, poses[i], sc);
    IntegrateScan(unbounded, scan, poses[i], sc);
    EvictBeyondRadius(bounded, poses[i].translation(), config);
  }
  EXPECT_LT(bounded.MemoryBytes(), unbounded.MemoryBytes() * 3 / 4);
  // So every kept leaf holds the same values as without eviction.
  size_t compared = 0;
  for (auto leaf = bounded.grid().tree().cbeginLeaf(); leaf; ++leaf) {
    const auto* other = unbounded.grid().tree().probeConstLeaf(leaf->origin());
    ASSERT_NE(other, nullptr);
    EXPECT_TRUE(SameLeaf(*leaf, *other)) << leaf->origin();
    ++compared;
  }
  EXPECT_GT(compared, 100u);
}

TEST(BoundedMap, BadParametersAreNamed) {
  Volume volume = LatticeVolume();
  const size_t leaves = volume.LeafCount();
  for (const double radius : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    BoundedMapConfig config;
    config.radius_m = radius;
    try {
      EvictBeyondRadius(volume, Eigen::Vector3d::Zero(), config);
      ADD_FAILURE() << "radius " << radius << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("radius_m"), std::string::npos) << e.what();
    }
  }
  try {
    EvictBeyondRadius(volume, Eigen::Vector3d(0.0, std::nan(""), 0.0), BoundedMapConfig());
    ADD_FAILURE() << "NaN sensor position accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_position"), std::string::npos) << e.what();
  }
  EXPECT_EQ(volume.LeafCount(), leaves);  // nothing touched by a refused call
}

}  // namespace
}  // namespace voxfuse
