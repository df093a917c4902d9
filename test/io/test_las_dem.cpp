// The DEM builder fed by the streaming LAS/LAZ reader: LAZ and LAS twins give the same map cell for cell, and
// streaming in small batches gives the same map as fusing the whole tile at once.
#include <voxfuse/fusion/elevation_integration.hpp>
#include <voxfuse/io/las.hpp>

#include <test_data.hpp>

#include <gtest/gtest.h>

namespace voxfuse {
namespace {

namespace fs = std::filesystem;

// What `voxfuse dem --las` does: batches relative to the reader's origin, posed at that origin.
ElevationMap DemOf(const fs::path& file, const io::LasStreamConfig& config, std::uint64_t* peak = nullptr) {
  io::LasPointReader reader(file, config);
  ElevationMapConfig map_config;
  map_config.cell_size_m = 10.0;
  map_config.origin_world = reader.origin();
  ElevationMap map(map_config);
  io::LasCloud batch;
  while (reader.Next(batch)) {
    PointCloud cloud;
    cloud.points = batch.points;
    IntegrateCloud(map, cloud, Pose(Eigen::Translation3d(reader.origin())), 0.0);
  }
  if (peak) *peak = reader.peak_batch_points();
  return map;
}

void ExpectSameCells(const ElevationMap& a, const ElevationMap& b) {
  ASSERT_EQ(a.size(), b.size());
  const auto &ca = a.cells(), &cb = b.cells();
  const auto &ka = a.keys(), &kb = b.keys();
  for (size_t i = 0; i < ca.size(); ++i) {
    // Bit-equal: the same points reach each cell in the same order.
    ASSERT_TRUE(ka[i] == kb[i]) << i;
    ASSERT_EQ(ca[i].count, cb[i].count) << i;
    ASSERT_EQ(ca[i].mean_m, cb[i].mean_m) << i;
    ASSERT_EQ(ca[i].variance_m2, cb[i].variance_m2) << i;
    ASSERT_EQ(ca[i].min_m, cb[i].min_m) << i;
    ASSERT_EQ(ca[i].max_m, cb[i].max_m) << i;
  }
}

TEST(LasDem, LazTwinAndSmallBatchesGiveTheSameDem) {
  VOXFUSE_REQUIRE_DATA("laz_las_pairs/simple.laz");
  const fs::path las = test::DataPath("laz_las_pairs/simple.las"), laz = test::DataPath("laz_las_pairs/simple.laz");
  io::LasStreamConfig whole;
  whole.las_batch_points = 1u << 20;
  const ElevationMap reference = DemOf(las, whole);
  ASSERT_GT(reference.size(), 10u);
  ExpectSameCells(DemOf(laz, {}), reference);
  io::LasStreamConfig small;
  small.las_batch_points = 64;
  std::uint64_t peak = 0;
  ExpectSameCells(DemOf(las, small, &peak), reference);
  EXPECT_EQ(peak, 64u);
}

}  // namespace
}  // namespace voxfuse
