#include <voxfuse/stereo/image.hpp>

#include <voxfuse/io/atomic_file.hpp>
#include <voxfuse/io/image_io.hpp>

#include "cv_util.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace voxfuse::stereo {

namespace fs = std::filesystem;
using detail::Fail;

GreyImage ToGrey(const RgbImage& rgb) {
  GreyImage grey(rgb.width, rgb.height);
  if (rgb.data.empty()) return grey;
  cv::Mat out = detail::Wrap(grey);
  cv::cvtColor(detail::Wrap(rgb), out, cv::COLOR_RGB2GRAY);
  return grey;
}

GreyImage ReadGrey(const fs::path& file) { return ToGrey(io::ReadRgb(file)); }

void WriteDisparityPng(const fs::path& file, const DisparityImage& disparity, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) Fail(file, "disparity scale must be positive");
  if (disparity.empty()) Fail(file, "empty disparity map");
  cv::Mat out(disparity.height, disparity.width, CV_16UC1);
  for (int v = 0; v < disparity.height; ++v) {
    auto* row = out.ptr<std::uint16_t>(v);
    for (int u = 0; u < disparity.width; ++u) {
      const double value = std::round(static_cast<double>(disparity(u, v)) * scale);
      row[u] = std::isfinite(value) && value > 0 && value <= 65535 ? static_cast<std::uint16_t>(value) : 0;
    }
  }
  io::WriteAtomically(file, [&](const fs::path& temporary) {
    bool ok = false;
    try {
      ok = cv::imwrite(temporary.string(), out);
    } catch (const cv::Exception& e) {
      Fail(file, std::string("cannot encode disparity PNG (") + e.what() + ")");
    }
    if (!ok) Fail(file, "cannot write disparity PNG (not a .png name, or an I/O error)");
  });
}

DisparityImage ReadDisparityPng(const fs::path& file, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) Fail(file, "disparity scale must be positive");
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) Fail(file, "no such disparity file");
  cv::Mat image;
  try {
    image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    Fail(file, std::string("cannot decode disparity image (") + e.what() + ")");
  }
  if (image.empty()) Fail(file, "not a readable image");
  if (image.channels() != 1) Fail(file, "disparity image must be single-channel, has " +
                                            std::to_string(image.channels()) + " channels");
  if (image.depth() != CV_8U && image.depth() != CV_16U) Fail(file, "disparity image must be 8- or 16-bit");
  cv::Mat values;
  image.convertTo(values, CV_32F, 1.0 / scale);
  DisparityImage disparity(values.cols, values.rows);
  for (int v = 0; v < values.rows; ++v)
    for (int u = 0; u < values.cols; ++u) disparity(u, v) = values.at<float>(v, u);
  return disparity;
}

}  // namespace voxfuse::stereo
