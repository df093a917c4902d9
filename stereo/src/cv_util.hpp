// Internal: cv::Mat headers over voxfuse images (no copies), and file-error helpers.
#pragma once

#include <voxfuse/core/error.hpp>
#include <voxfuse/core/types.hpp>

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace voxfuse::stereo::detail {

[[noreturn]] inline void Fail(const std::filesystem::path& file, const std::string& what) {
  throw Error(file.string() + ": " + what);
}

inline cv::Mat Wrap(Image<std::uint8_t>& image) { return {image.height, image.width, CV_8UC1, image.data.data()}; }
inline cv::Mat Wrap(const Image<std::uint8_t>& image) {
  return {image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data.data())};
}
inline cv::Mat Wrap(Image<float>& image) { return {image.height, image.width, CV_32FC1, image.data.data()}; }
inline cv::Mat Wrap(const Image<float>& image) {
  return {image.height, image.width, CV_32FC1, const_cast<float*>(image.data.data())};
}
inline cv::Mat Wrap(const RgbImage& image) {
  return {image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data())};
}

}  // namespace voxfuse::stereo::detail
