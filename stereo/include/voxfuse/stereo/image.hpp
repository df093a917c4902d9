// Grey images for matching, and disparity maps as PNG files.
#pragma once

#include <voxfuse/core/types.hpp>

#include <cstdint>
#include <filesystem>

namespace voxfuse::stereo {

/// 8-bit single-channel image (row-major), what the matchers work on.
using GreyImage = Image<std::uint8_t>;
/// Disparity map of the left image [px]: x_right = x_left - d; 0 = no estimate (also what a match at infinity,
/// d = 0, gives: it has no depth).
using DisparityImage = Image<float>;

/// Luma of an RGB image, round(0.299 R + 0.587 G + 0.114 B) (ITU-R BT.601, OpenCV's weights).
GreyImage ToGrey(const RgbImage& rgb);

/// Reads any 8-bit image OpenCV decodes as grey (colour converted by ToGrey).
/// @throw voxfuse::Error naming the file when missing or not a readable image.
GreyImage ReadGrey(const std::filesystem::path& file);

/// Writes `disparity` as a 16-bit grey PNG of round(d * scale) (0 = none; KITTI's convention with scale 256),
/// atomically (io::WriteAtomically). Values that round beyond 65535, negative and non-finite ones are written
/// as 0 (none) rather than wrapped. @throw voxfuse::Error naming the file when scale is not positive or the
/// write fails.
void WriteDisparityPng(const std::filesystem::path& file, const DisparityImage& disparity, double scale = 256.0);

/// Reads an 8- or 16-bit single-channel disparity PNG as d = value / scale (0 stays 0 = none); Middlebury 2003
/// ground truth is 8-bit with scale 4, WriteDisparityPng's output 16-bit with scale 256.
/// @throw voxfuse::Error naming the file when missing, not single-channel 8/16-bit, or scale is not positive.
DisparityImage ReadDisparityPng(const std::filesystem::path& file, double scale);

}  // namespace voxfuse::stereo
