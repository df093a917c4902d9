// Depth and colour images as PNG (OpenCV imgcodecs underneath).
#pragma once

#include <voxfuse/core/types.hpp>

#include <cstdint>
#include <filesystem>

namespace voxfuse::io {

/// Largest depth image ReadDepthPng decodes (64 Mpixel: 256 MB as float; depth cameras give 0.3-2 Mpixel).
constexpr std::uint64_t kMaxDepthPixels = 64ull << 20;

/// Reads a 16-bit single-channel depth PNG and converts to metres: depth_m = value / depth_scale, with 0 kept as
/// "invalid". `depth_scale` is units per metre (1000 for 7-Scenes millimetres, 5000 for TUM).
/// @throw voxfuse::Error naming the file when missing, not a PNG (a JPEG is named as such), unreadable, not
/// 16-bit, not single-channel, larger than kMaxDepthPixels (checked from its header, before decoding), or when
/// depth_scale is not positive.
DepthImage ReadDepthPng(const std::filesystem::path& file, double depth_scale);

/// Writes depth as a 16-bit PNG: value = round(depth_m * depth_scale); invalid (<= 0, NaN) pixels become 0.
/// Depths beyond 65535 / depth_scale metres are stored as 0 (invalid) rather than wrapped. Atomic.
/// @throw voxfuse::Error naming the file on bad arguments or a failed write.
void WriteDepthPng16(const std::filesystem::path& file, const DepthImage& depth, double depth_scale);

/// Writes an 8-bit RGB image as PNG (atomic). @throw voxfuse::Error naming the file.
void WritePng(const std::filesystem::path& file, const RgbImage& image);

/// Reads any 8-bit image OpenCV understands (PNG, JPEG, ...) as RGB; grey images are expanded to RGB and
/// alpha is dropped. @throw voxfuse::Error naming the file when missing or not a readable image.
RgbImage ReadRgb(const std::filesystem::path& file);

}  // namespace voxfuse::io
