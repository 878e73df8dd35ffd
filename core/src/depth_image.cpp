#include "clothloop/core/depth_image.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"

namespace clothloop {
namespace {

bool is_tiff(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".tif" || ext == ".tiff" || ext == ".TIF" || ext == ".TIFF";
}

}  // namespace

cv::Mat1f read_depth_image(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (!std::filesystem::exists(path)) throw InputError(name + ": depth image not found");
  const cv::Mat raw = cv::imread(name, cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw InputError(name + ": not a readable image");
  if (raw.channels() != 1)
    throw InputError(name + ": depth image must have one channel, found " +
                     std::to_string(raw.channels()));
  cv::Mat1f depth(raw.rows, raw.cols);
  if (raw.depth() == CV_16U) {
    for (int r = 0; r < raw.rows; ++r)
      for (int c = 0; c < raw.cols; ++c) {
        const uint16_t mm = raw.at<uint16_t>(r, c);
        depth(r, c) = mm == 0 ? NAN : float(mm) * 0.001f;
      }
  } else if (raw.depth() == CV_32F) {
    for (int r = 0; r < raw.rows; ++r)
      for (int c = 0; c < raw.cols; ++c) {
        const float m = raw.at<float>(r, c);
        depth(r, c) = (std::isfinite(m) && m > 0) ? m : NAN;
      }
  } else {
    throw InputError(name + ": depth image must be 16-bit (mm) or float32 (m); this one is " +
                     (raw.depth() == CV_8U ? std::string("8-bit") : "of another type"));
  }
  bool any = false;
  for (int r = 0; r < depth.rows && !any; ++r)
    for (int c = 0; c < depth.cols && !any; ++c) any = std::isfinite(depth(r, c));
  if (!any) throw InputError(name + ": depth image holds no valid reading");
  return depth;
}

void write_depth_image(const std::filesystem::path& path, const cv::Mat1f& depth_m) {
  const std::filesystem::path temporary = temporary_beside(path);
  bool ok;
  if (is_tiff(path)) {
    ok = cv::imwrite(temporary.string(), depth_m);
  } else {
    cv::Mat_<uint16_t> mm(depth_m.rows, depth_m.cols);
    for (int r = 0; r < depth_m.rows; ++r)
      for (int c = 0; c < depth_m.cols; ++c) {
        const float m = depth_m(r, c);
        mm(r, c) = (std::isfinite(m) && m > 0) ? uint16_t(std::lround(std::min(m * 1000.0f, 65535.0f))) : 0;
      }
    ok = cv::imwrite(temporary.string(), mm);
  }
  if (!ok) throw std::runtime_error("cannot write " + path.string());
  commit_temporary(temporary, path);
}

void write_image(const std::filesystem::path& path, const cv::Mat& image) {
  const std::filesystem::path temporary = temporary_beside(path);
  if (!cv::imwrite(temporary.string(), image)) throw std::runtime_error("cannot write " + path.string());
  commit_temporary(temporary, path);
}

}  // namespace clothloop
