#include <voxfuse/io/image_io.hpp>

#include <voxfuse/io/atomic_file.hpp>

#include "file_util.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

namespace voxfuse::io {
namespace {

namespace fs = std::filesystem;
using detail::Fail;

cv::Mat ReadOrFail(const fs::path& file, int flags) {
  detail::RequireRegularFile(file, "image file");
  cv::Mat image;
  try {
    image = cv::imread(file.string(), flags);
  } catch (const cv::Exception& e) {
    Fail(file, std::string("cannot decode image (") + e.what() + ")");
  }
  if (image.empty()) Fail(file, "not a readable image (unknown format, truncated or corrupt)");
  return image;
}

void WriteOrFail(const fs::path& file, const cv::Mat& image) {
  WriteAtomically(file, [&](const fs::path& temporary) {
    bool ok = false;
    try {
      ok = cv::imwrite(temporary.string(), image);
    } catch (const cv::Exception& e) {
      Fail(file, std::string("cannot encode image (") + e.what() + ")");
    }
    if (!ok) Fail(file, "cannot write image (unsupported extension or I/O error)");
  });
}

// Checks a depth PNG's signature and IHDR chunk before any pixel is decoded, so a foreign file is named for what
// it is and an absurd size is refused before its allocation.
void CheckDepthPngHeader(const fs::path& file) {
  detail::RequireRegularFile(file, "depth PNG");
  std::ifstream in(file, std::ios::binary);
  unsigned char h[26] = {};
  in.read(reinterpret_cast<char*>(h), sizeof h);
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() < 8 || !std::equal(signature, signature + 8, h)) {
    const bool jpeg = in.gcount() >= 3 && h[0] == 0xff && h[1] == 0xd8 && h[2] == 0xff;
    Fail(file, std::string("not a PNG file (no PNG signature") + (jpeg ? "; it is a JPEG)" : ")"));
  }
  if (in.gcount() < 26 || std::string(reinterpret_cast<const char*>(h + 12), 4) != "IHDR")
    Fail(file, "truncated PNG: no IHDR chunk");
  auto be32 = [&](int at) {
    return static_cast<std::uint32_t>(h[at]) << 24 | static_cast<std::uint32_t>(h[at + 1]) << 16 |
           static_cast<std::uint32_t>(h[at + 2]) << 8 | h[at + 3];
  };
  const std::uint64_t width = be32(16), height = be32(20);
  if (width == 0 || height == 0 || width * height > kMaxDepthPixels)
    Fail(file, "depth PNG of " + std::to_string(width) + "x" + std::to_string(height) + " pixels (at most " +
                   std::to_string(kMaxDepthPixels) + " pixels are read)");
  if (h[24] != 16)
    Fail(file, "depth PNG must be 16-bit, this one is " + std::to_string(static_cast<int>(h[24])) + "-bit");
  if (h[25] != 0)
    Fail(file, "depth PNG must be single-channel (greyscale), this one has colour type " +
                   std::to_string(static_cast<int>(h[25])));
}

}  // namespace

DepthImage ReadDepthPng(const fs::path& file, double depth_scale) {
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale))
    Fail(file, "depth_scale must be positive, got " + std::to_string(depth_scale));
  CheckDepthPngHeader(file);
  const cv::Mat raw = ReadOrFail(file, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (raw.depth() != CV_16U)
    Fail(file, std::string("depth PNG must be 16-bit, this one is ") + (raw.depth() == CV_8U ? "8-bit" : "not 16-bit"));
  if (raw.channels() != 1)
    Fail(file, "depth PNG must be single-channel, this one has " + std::to_string(raw.channels()) + " channels");
  DepthImage depth(raw.cols, raw.rows, 0.0f);
  const double inv_scale = 1.0 / depth_scale;
  for (int v = 0; v < raw.rows; ++v) {
    const auto* row = raw.ptr<std::uint16_t>(v);
    float* out = &depth.data[static_cast<size_t>(v) * raw.cols];
    for (int u = 0; u < raw.cols; ++u) out[u] = static_cast<float>(row[u] * inv_scale);
  }
  return depth;
}

void WriteDepthPng16(const fs::path& file, const DepthImage& depth, double depth_scale) {
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale))
    Fail(file, "depth_scale must be positive, got " + std::to_string(depth_scale));
  if (depth.width <= 0 || depth.height <= 0 || depth.data.size() != static_cast<size_t>(depth.width) * depth.height)
    Fail(file, "depth image is empty or its size does not match width x height");
  cv::Mat raw(depth.height, depth.width, CV_16UC1);
  for (int v = 0; v < depth.height; ++v) {
    auto* row = raw.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth.width; ++u) {
      const double value = std::round(static_cast<double>(depth(u, v)) * depth_scale);
      row[u] = (value > 0.0 && value <= 65535.0) ? static_cast<std::uint16_t>(value) : 0;  // NaN fails both
    }
  }
  WriteOrFail(file, raw);
}

void WritePng(const fs::path& file, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 || image.data.size() != static_cast<size_t>(image.width) * image.height * 3)
    Fail(file, "RGB image is empty or its size does not match width x height x 3");
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  WriteOrFail(file, bgr);
}

RgbImage ReadRgb(const fs::path& file) {
  const cv::Mat raw = ReadOrFail(file, cv::IMREAD_COLOR);  // 8-bit BGR, grey expanded, alpha dropped
  RgbImage image(raw.cols, raw.rows);
  cv::Mat rgb(raw.rows, raw.cols, CV_8UC3, image.data.data());
  cv::cvtColor(raw, rgb, cv::COLOR_BGR2RGB);
  return image;
}

}  // namespace voxfuse::io
