// PCD / PLY readers on the real datasets (counts and values checked against an independent Python decoder of the
// same files: tools/pcd_oracle.py) and on synthetic files, plus round trips and malformed input.
#include <voxfuse/io/point_cloud_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <cstring>
#include <random>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

Eigen::Vector3d Mean(const PointCloud& cloud) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) sum += p;
  return sum / static_cast<double>(cloud.size());
}

TEST(Pcd, BinaryCompressedWithNaNs) {
  VOXFUSE_REQUIRE_DATA("pcl_object_recognition/milk_cartoon_all_small_clorox.pcd");
  const auto read = ReadPcd(test::DataPath("pcl_object_recognition/milk_cartoon_all_small_clorox.pcd"));
  EXPECT_EQ(read.info.format, "pcd binary_compressed");
  EXPECT_EQ(read.info.points_in_file, 307200u);  // organised 640 x 480
  EXPECT_EQ(read.info.width, 640);
  EXPECT_EQ(read.info.height, 480);
  // 241407 finite points, 65793 NaN pixels (independent decoder).
  EXPECT_EQ(read.cloud.size(), 241407u);
  EXPECT_EQ(read.info.dropped_non_finite, 307200u - 241407u);
  ASSERT_EQ(read.cloud.colors.size(), read.cloud.size());
  EXPECT_FALSE(read.cloud.HasNormals());
  EXPECT_EQ(read.cloud.points[0], Eigen::Vector3d(0.9656456708908081, -0.8480228781700134, 1.9919999837875366));
  EXPECT_EQ((read.cloud.colors[0] * 255.0f).array().round().matrix(), Eigen::Vector3f(88, 85, 68));
  EXPECT_LT((Mean(read.cloud) - Eigen::Vector3d(0.009068567, -0.088555754, 0.904892480)).norm(), 1e-8);  // printed 9 dp
  ASSERT_TRUE(read.cloud.T_cloud_sensor);
  EXPECT_TRUE(read.cloud.T_cloud_sensor->isApprox(Pose::Identity()));
}

TEST(Pcd, MilkModels) {
  VOXFUSE_REQUIRE_DATA("pcl_object_recognition/milk_color.pcd");
  const PointCloud milk = ReadPointCloud(test::DataPath("pcl_object_recognition/milk.pcd"));
  const PointCloud color = ReadPointCloud(test::DataPath("pcl_object_recognition/milk_color.pcd"));
  ASSERT_EQ(milk.size(), 13704u);
  ASSERT_EQ(color.size(), 13704u);
  EXPECT_TRUE(milk.colors.empty());
  EXPECT_EQ(milk.points, color.points);
  EXPECT_EQ((color.colors[0] * 255.0f).array().round().matrix(), Eigen::Vector3f(103, 90, 85));
  EXPECT_LT((Mean(milk) - Eigen::Vector3d(-0.056210166, -0.136754037, 0.774228645)).norm(), 1e-8);
}

TEST(Pcd, BinaryLidarScans) {
  VOXFUSE_REQUIRE_DATA("lidar_pair_fast_gicp/251370668.pcd");
  const auto target = ReadPcd(test::DataPath("lidar_pair_fast_gicp/251370668.pcd"));
  EXPECT_EQ(target.info.format, "pcd binary");
  EXPECT_EQ(target.info.fields, (std::vector<std::string>{"x", "y", "z", "intensity"}));
  ASSERT_EQ(target.cloud.size(), 69088u);
  EXPECT_EQ(target.cloud.points[0], Eigen::Vector3d(0.0031398916617035866, 2.570034980773926, -1.5241568088531494));
  EXPECT_LT((Mean(target.cloud) - Eigen::Vector3d(0.323084260, -0.978000290, -0.628721926)).norm(), 1e-8);
  EXPECT_EQ(ReadPointCloud(test::DataPath("lidar_pair_fast_gicp/251371071.pcd")).size(), 69792u);
  VOXFUSE_REQUIRE_DATA("hdl_localization_map/map2_west_x_le_0.pcd");
  const PointCloud map = ReadPointCloud(test::DataPath("hdl_localization_map/map2_west_x_le_0.pcd"));
  ASSERT_EQ(map.size(), 52273u);
  EXPECT_LT((Mean(map) - Eigen::Vector3d(-7.935895594, -0.795489246, -0.589302530)).norm(), 1e-8);
  for (const auto& p : map.points) ASSERT_LE(p.x(), 0.0);  // SOURCE.md: the x <= 0 half
}

TEST(Ply, StanfordBunnyAsciiCrlfWithRangeGrid) {
  VOXFUSE_REQUIRE_DATA("stanford_bunny_scans/bun000.ply");
  const auto read = ReadPly(test::DataPath("stanford_bunny_scans/bun000.ply"));
  EXPECT_EQ(read.info.format, "ply ascii");
  ASSERT_EQ(read.cloud.size(), 40256u);  // SOURCE.md vertex count; range_grid (204800 lists) skipped
  // First and last vertex lines of the file.
  EXPECT_EQ(read.cloud.points.front(), Eigen::Vector3d(-0.06325, 0.0359793, 0.0420873));
  EXPECT_EQ(read.cloud.points.back(), Eigen::Vector3d(-0.018, 0.18794, -0.0197253));
}

TEST(Ply, ThreeDMatchBinary) {
  VOXFUSE_REQUIRE_DATA("3dmatch_redkitchen_pair/cloud_bin_0.ply");
  const PointCloud cloud = ReadPointCloud(test::DataPath("3dmatch_redkitchen_pair/cloud_bin_0.ply"));
  ASSERT_EQ(cloud.size(), 258342u);  // SOURCE.md
  EXPECT_EQ(cloud.points.front(), Eigen::Vector3d(0.04799997806549072, 0.21599996089935303, 0.800000011920929));
  EXPECT_EQ(cloud.points.back(), Eigen::Vector3d(-0.4259999990463257, -1.3199999332427979, 3.49399995803833));
  EXPECT_EQ(ReadPointCloud(test::DataPath("3dmatch_redkitchen_pair/cloud_bin_4.ply")).size(), 313395u);
}

PointCloud RandomCloud(size_t n, bool normals, bool colors, double offset = 0.0) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::uniform_int_distribution<int> c(0, 255);
  PointCloud cloud;
  for (size_t i = 0; i < n; ++i) {
    cloud.points.emplace_back(u(rng) + offset, u(rng), u(rng));
    if (normals) cloud.normals.push_back(Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
    if (colors) cloud.colors.emplace_back(c(rng) / 255.0f, c(rng) / 255.0f, c(rng) / 255.0f);
  }
  return cloud;
}

void ExpectCloudsMatch(const PointCloud& a, const PointCloud& b, double tolerance) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_LE((a.points[i] - b.points[i]).cwiseAbs().maxCoeff(), tolerance);
    if (!a.normals.empty()) {
      ASSERT_LE((a.normals[i] - b.normals[i]).cwiseAbs().maxCoeff(), 1e-7);  // float32 of a unit vector
    }
    if (!a.colors.empty()) {
      ASSERT_LE((a.colors[i] - b.colors[i]).cwiseAbs().maxCoeff(), 1e-6f);  // k/255 survives the uchar exactly
    }
  }
}

TEST(PointCloudIo, RoundTrips) {
  const auto dir = test::ScratchDir("cloud_roundtrip");
  PointCloud cloud = RandomCloud(500, true, true);
  Pose viewpoint = Pose::Identity();
  viewpoint.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  viewpoint.translation() = Eigen::Vector3d(1, 2, 3);
  cloud.T_cloud_sensor = viewpoint;
  WritePcd(dir / "c.pcd", cloud);
  const PointCloud pcd = ReadPointCloud(dir / "c.pcd");
  ExpectCloudsMatch(cloud, pcd, 5e-7);  // float32 of |x| <= 5: half an ulp is 2.4e-7
  ASSERT_TRUE(pcd.T_cloud_sensor);
  EXPECT_TRUE(pcd.T_cloud_sensor->isApprox(viewpoint, 1e-12));
  WritePointCloudPly(dir / "c.ply", cloud);
  ExpectCloudsMatch(cloud, ReadPointCloud(dir / "c.ply"), 5e-7);
  // Far from the origin (UTM-like 500 km), float64 coordinates keep the points exactly.
  const PointCloud far = RandomCloud(100, false, false, 5.0e5);
  WritePcd(dir / "far.pcd", far, {true});
  ExpectCloudsMatch(far, ReadPointCloud(dir / "far.pcd"), 0.0);
  WritePointCloudPly(dir / "far.ply", far, {true});
  ExpectCloudsMatch(far, ReadPointCloud(dir / "far.ply"), 0.0);
}

const char* kAsciiHeader =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z rgb intensity\nSIZE 4 4 8 4 4 4 4 4\n"
    "TYPE F F F F F F F F\nCOUNT 1 1 1 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0.5 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n";

TEST(Pcd, AsciiWithNormalsPackedRgbAndNaN) {
  const auto file = test::ScratchDir("pcd_ascii") / "a.pcd";
  // rgb 0x00408001 packed into float bits is a subnormal (~5.9e-39): PCL writes such values as text.
  const std::uint32_t packed = 0x00408001u;
  float as_float;
  std::memcpy(&as_float, &packed, 4);
  char rgb[64];
  std::snprintf(rgb, sizeof(rgb), "%.9g", as_float);
  test::WriteBytes(file, std::string(kAsciiHeader) + "1 2 3.25 0 0 1 " + rgb + " 7\r\nnan nan nan 0 0 1 " + rgb +
                             " 7\r\n4 5 6 nan 0 0 " + rgb + " 7\r\n");
  const auto read = ReadPcd(file);
  EXPECT_EQ(read.info.format, "pcd ascii");
  ASSERT_EQ(read.cloud.size(), 1u);  // NaN point and NaN normal dropped
  EXPECT_EQ(read.info.dropped_non_finite, 2u);
  EXPECT_EQ(read.cloud.points[0], Eigen::Vector3d(1, 2, 3.25));
  EXPECT_EQ(read.cloud.normals[0], Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ((read.cloud.colors[0] * 255.0f).array().round().matrix(), Eigen::Vector3f(64, 128, 1));
  EXPECT_EQ(read.cloud.T_cloud_sensor->translation(), Eigen::Vector3d(0.5, 0, 0));
}

// A hand-made binary_compressed file: 2 points, fields x y z (float32), so the SoA payload is 24 bytes.
std::string CompressedPcd(const std::string& lzf, std::uint32_t uncompressed) {
  std::string s =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\n"
      "DATA binary_compressed\n";
  const auto compressed = static_cast<std::uint32_t>(lzf.size());
  s.append(reinterpret_cast<const char*>(&compressed), 4);
  s.append(reinterpret_cast<const char*>(&uncompressed), 4);
  return s + lzf;
}

TEST(Pcd, LzfLiteralAndOverlappingBackReference) {
  const auto dir = test::ScratchDir("pcd_lzf");
  // x = {1, 1}, y = {1, 1}, z = {2, 2}: literal 4 bytes (1.0f), then a back reference of 12 bytes at distance 4
  // (overlapping: repeats 1.0f three times), then literal 1.0f... no: z is 2.0f twice = literal 4 + ref 4 at 4.
  const float one = 1.0f, two = 2.0f;
  std::string lzf;
  lzf += static_cast<char>(3);  // literal run of 4
  lzf.append(reinterpret_cast<const char*>(&one), 4);
  lzf += static_cast<char>((7 << 5) | 0);  // length 7 + extra
  lzf += static_cast<char>(12 - 2 - 7);    // total length 12
  lzf += static_cast<char>(3);             // distance 3 + 1 = 4
  lzf += static_cast<char>(3);
  lzf.append(reinterpret_cast<const char*>(&two), 4);
  lzf += static_cast<char>((2 << 5) | 0);  // length 2 + 2 = 4
  lzf += static_cast<char>(3);             // distance 4
  test::WriteBytes(dir / "ok.pcd", CompressedPcd(lzf, 24));
  const PointCloud cloud = ReadPointCloud(dir / "ok.pcd");
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.points[0], Eigen::Vector3d(1, 1, 2));
  EXPECT_EQ(cloud.points[1], Eigen::Vector3d(1, 1, 2));
  EXPECT_FALSE(cloud.T_cloud_sensor);  // no VIEWPOINT line

  std::string bad_ref = lzf;
  bad_ref[7] = static_cast<char>(40);  // distance 41 > bytes written
  test::WriteBytes(dir / "badref.pcd", CompressedPcd(bad_ref, 24));
  ExpectErrorNaming([&] { ReadPcd(dir / "badref.pcd"); }, dir / "badref.pcd", "back reference");
  test::WriteBytes(dir / "short.pcd", CompressedPcd(lzf.substr(0, lzf.size() - 2), 24));
  ExpectErrorNaming([&] { ReadPcd(dir / "short.pcd"); }, dir / "short.pcd", "corrupt");
  test::WriteBytes(dir / "size.pcd", CompressedPcd(lzf, 28));
  ExpectErrorNaming([&] { ReadPcd(dir / "size.pcd"); }, dir / "size.pcd", "uncompressed size");
}

TEST(Pcd, MalformedFilesNameFile) {
  const auto dir = test::ScratchDir("pcd_bad");
  ExpectErrorNaming([&] { ReadPcd(dir / "none.pcd"); }, dir / "none.pcd", "no such");
  test::WriteBytes(dir / "text.pcd", "hello world\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "text.pcd"); }, dir / "text.pcd", "header");
  const std::string head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nHEIGHT 1\n";
  test::WriteBytes(dir / "trunc.pcd", head + "WIDTH 10\nPOINTS 10\nDATA binary\n" + std::string(12 * 9 + 5, '\0'));
  ExpectErrorNaming([&] { ReadPcd(dir / "trunc.pcd"); }, dir / "trunc.pcd", "truncated");
  test::WriteBytes(dir / "absurd.pcd", head + "WIDTH 4000000000000\nPOINTS 4000000000000\nDATA binary\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "absurd.pcd"); }, dir / "absurd.pcd", "absurd");
  test::WriteBytes(dir / "huge.pcd", head + "WIDTH 100000000\nPOINTS 100000000\nDATA ascii\n1 2 3\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "huge.pcd"); }, dir / "huge.pcd", "truncated");
  test::WriteBytes(dir / "count.pcd", head + "WIDTH 10\nPOINTS 11\nDATA ascii\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "count.pcd"); }, dir / "count.pcd", "POINTS");
  test::WriteBytes(dir / "noz.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "noz.pcd"); }, dir / "noz.pcd", "x y z");
  test::WriteBytes(dir / "sizes.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nDATA ascii\n1 2 3\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "sizes.pcd"); }, dir / "sizes.pcd", "SIZE");
  test::WriteBytes(dir / "junk.pcd", head + "WIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 five 6\n");
  ExpectErrorNaming([&] { ReadPcd(dir / "junk.pcd"); }, dir / "junk.pcd", "point 1");
  ExpectErrorNaming([&] { ReadPointCloud(dir / "cloud.xyz"); }, dir / "cloud.xyz", "extension");
}

TEST(Ply, BigEndianDoubleWithColorsAndFaces) {
  const auto file = test::ScratchDir("ply_be") / "be.ply";
  std::string s =
      "ply\r\nformat binary_big_endian 1.0\r\nelement vertex 2\r\nproperty double x\r\nproperty double y\r\n"
      "property double z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n";
  auto put_be = [&](auto v) {
    char b[sizeof(v)];
    std::memcpy(b, &v, sizeof(v));
    for (size_t i = sizeof(v); i-- > 0;) s += b[i];
  };
  put_be(1.5), put_be(-2.0), put_be(1e6 + 0.001), s += std::string("\xff\x80\x00", 3);
  put_be(3.0), put_be(4.0), put_be(5.0), s += std::string("\x00\x00\x01", 3);
  s += '\x03', put_be(0), put_be(1), put_be(1);
  test::WriteBytes(file, s);
  const auto read = ReadPly(file);
  EXPECT_EQ(read.info.format, "ply binary_big_endian");
  ASSERT_EQ(read.cloud.size(), 2u);
  EXPECT_EQ(read.cloud.points[0], Eigen::Vector3d(1.5, -2.0, 1e6 + 0.001));
  EXPECT_EQ(read.cloud.colors[0], Eigen::Vector3f(1.0f, 128 / 255.0f, 0.0f));
  EXPECT_EQ(read.cloud.points[1], Eigen::Vector3d(3, 4, 5));
}

TEST(Ply, MalformedFilesNameFile) {
  const auto dir = test::ScratchDir("ply_bad");
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  test::WriteBytes(dir / "trunc.ply", head + std::string(12 * 4 + 3, '\0'));
  ExpectErrorNaming([&] { ReadPly(dir / "trunc.ply"); }, dir / "trunc.ply", "truncated");
  test::WriteBytes(dir / "absurd.ply",
                   "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\n"
                   "property float y\nproperty float z\nend_header\n1 2 3\n");
  ExpectErrorNaming([&] { ReadPly(dir / "absurd.ply"); }, dir / "absurd.ply", "truncated");
  test::WriteBytes(dir / "noz.ply",
                   "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n");
  ExpectErrorNaming([&] { ReadPly(dir / "noz.ply"); }, dir / "noz.ply", "'z'");
  test::WriteBytes(dir / "noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n");
  ExpectErrorNaming([&] { ReadPly(dir / "noend.ply"); }, dir / "noend.ply", "end_header");
  test::WriteBytes(dir / "notply.ply", "solid cube\n");
  ExpectErrorNaming([&] { ReadPly(dir / "notply.ply"); }, dir / "notply.ply", "'ply'");
  test::WriteBytes(dir / "ascii.ply",
                   "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                   "property float z\nend_header\n1 2 3\n4 5\n");
  ExpectErrorNaming([&] { ReadPly(dir / "ascii.ply"); }, dir / "ascii.ply", "item 1");
}

}  // namespace
}  // namespace voxfuse::io
