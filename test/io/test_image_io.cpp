#include <voxfuse/io/image_io.hpp>

#include "io_test_util.hpp"
#include "test_data.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using test::ExpectErrorNaming;

TEST(ImageIo, SevenScenesDepthPngInMetres) {
  VOXFUSE_REQUIRE_DATA("sevenscenes_tsdf_fusion/frames/frame-000000.depth.png");
  const DepthImage depth =
      ReadDepthPng(test::DataPath("sevenscenes_tsdf_fusion/frames/frame-000000.depth.png"), 1000.0);
  ASSERT_EQ(depth.width, 640);
  ASSERT_EQ(depth.height, 480);
  // SOURCE.md: frame 0 valid range 801-3493 mm; exact in float to 1e-6 m.
  float lo = 1e9f, hi = 0.0f;
  for (float d : depth.data)
    if (d > 0.0f) lo = std::min(lo, d), hi = std::max(hi, d);
  EXPECT_NEAR(lo, 0.801f, 1e-6f);
  EXPECT_NEAR(hi, 3.493f, 1e-6f);
}

TEST(ImageIo, DepthRoundTripQuantisesToScale) {
  const auto file = test::ScratchDir("depth_roundtrip") / "d.png";
  DepthImage depth(7, 5, 0.0f);
  for (int v = 0; v < 5; ++v)
    for (int u = 0; u < 7; ++u) depth(u, v) = 0.5f + 0.1234567f * u + v;
  depth(0, 0) = 0.0f;                                     // invalid stays invalid
  depth(1, 0) = std::numeric_limits<float>::quiet_NaN();  // NaN -> invalid
  depth(2, 0) = 20.0f;                                    // beyond 65535 / 5000 = 13.1 m -> invalid
  WriteDepthPng16(file, depth, 5000.0);
  const DepthImage back = ReadDepthPng(file, 5000.0);
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  EXPECT_EQ(back(0, 0), 0.0f);
  EXPECT_EQ(back(1, 0), 0.0f);
  EXPECT_EQ(back(2, 0), 0.0f);
  for (int v = 1; v < 5; ++v)
    for (int u = 0; u < 7; ++u) EXPECT_NEAR(back(u, v), depth(u, v), 0.5 / 5000.0 + 1e-6);  // half a unit
}

TEST(ImageIo, DepthErrorsNameFile) {
  const auto dir = test::ScratchDir("depth_errors");
  ExpectErrorNaming([&] { ReadDepthPng(dir / "missing.png", 1000.0); }, dir / "missing.png", "no such");
  const auto grey8 = dir / "grey8.png";
  cv::imwrite(grey8.string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  ExpectErrorNaming([&] { ReadDepthPng(grey8, 1000.0); }, grey8, "16-bit");
  const auto colour16 = dir / "colour16.png";
  cv::imwrite(colour16.string(), cv::Mat(4, 4, CV_16UC3, cv::Scalar(9, 9, 9)));
  ExpectErrorNaming([&] { ReadDepthPng(colour16, 1000.0); }, colour16, "single-channel");
  const auto junk = dir / "junk.png";
  test::WriteBytes(junk, "not a png");
  ExpectErrorNaming([&] { ReadDepthPng(junk, 1000.0); }, junk);
  ExpectErrorNaming([&] { ReadDepthPng(grey8, 0.0); }, grey8, "depth_scale");
  // A JPEG renamed .depth.png is named as a JPEG, not as an 8-bit PNG.
  const auto jpeg = dir / "photo.depth.png";
  cv::imwrite((dir / "photo.jpg").string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(9)));
  std::filesystem::rename(dir / "photo.jpg", jpeg);
  ExpectErrorNaming([&] { ReadDepthPng(jpeg, 1000.0); }, jpeg, "it is a JPEG");
  // A header claiming 30000 x 30000 pixels is refused from its IHDR, before 1.8 GB would be decoded.
  std::string huge("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\x75\x30\0\0\x75\x30\x10\0", 26);
  const auto big = dir / "huge.png";
  test::WriteBytes(big, huge + std::string(64, '\0'));
  ExpectErrorNaming([&] { ReadDepthPng(big, 1000.0); }, big, "30000x30000");
}

TEST(ImageIo, RgbRoundTripIsExact) {
  const auto file = test::ScratchDir("rgb_roundtrip") / "c.png";
  RgbImage image(6, 3);
  for (size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<std::uint8_t>(i * 37);
  WritePng(file, image);
  const RgbImage back = ReadRgb(file);
  ASSERT_EQ(back.width, 6);
  ASSERT_EQ(back.height, 3);
  EXPECT_EQ(back.data, image.data);  // PNG is lossless and channel order must survive
  ExpectErrorNaming([&] { ReadRgb(file.parent_path() / "none.png"); }, file.parent_path() / "none.png");
}

TEST(ImageIo, FailedWriteKeepsExistingFile) {
  const auto file = test::ScratchDir("depth_keep") / "d.png";
  WriteDepthPng16(file, DepthImage(3, 3, 1.0f), 1000.0);
  const std::string before = test::ReadBytes(file);
  ExpectErrorNaming([&] { WriteDepthPng16(file, DepthImage(), 1000.0); }, file);
  EXPECT_EQ(test::ReadBytes(file), before);
}

}  // namespace
}  // namespace voxfuse::io
