#include "clothloop/core/depth_image.h"

#include <array>
#include <cmath>
#include <cstdint>

#include "clothloop/core/camera.h"
#include "clothloop/core/errors.h"
#include "clothloop/core/files.h"
#include "image_codecs.h"

namespace clothloop {
namespace {

bool is_tiff(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  return ext == ".tif" || ext == ".tiff" || ext == ".TIF" || ext == ".TIFF";
}

uint32_t big_endian(const std::string& b, size_t at, size_t bytes) {
  uint32_t value = 0;
  for (size_t k = 0; k < bytes; ++k) value = (value << 8) | uint8_t(b[at + k]);
  return value;
}

uint32_t little_endian(const std::string& b, size_t at, size_t bytes) {
  uint32_t value = 0;
  for (size_t k = bytes; k-- > 0;) value = (value << 8) | uint8_t(b[at + k]);
  return value;
}

/// Width and height from a TIFF's first image directory (tags 256, 257), or {0, 0}.
std::array<uint32_t, 2> tiff_size(const std::string& b) {
  const bool little = b.compare(0, 4, std::string("II*\0", 4)) == 0;
  if (!little && b.compare(0, 4, std::string("MM\0*", 4)) != 0) return {0, 0};
  auto get = [&](size_t at, size_t bytes) { return little ? little_endian(b, at, bytes) : big_endian(b, at, bytes); };
  const size_t ifd = get(4, 4);
  if (ifd + 2 > b.size()) return {0, 0};
  const size_t entries = get(ifd, 2);
  std::array<uint32_t, 2> size{0, 0};
  for (size_t e = 0; e < entries && ifd + 2 + 12 * (e + 1) <= b.size(); ++e) {
    const size_t at = ifd + 2 + 12 * e;
    const uint32_t tag = get(at, 2), type = get(at + 2, 2);
    const uint32_t value = type == 3 ? get(at + 8, 2) : type == 4 ? get(at + 8, 4) : 0;
    if (tag == 256) size[0] = value;
    if (tag == 257) size[1] = value;
  }
  return size;
}

bool is_png(const std::string& b) { return b.size() >= 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0; }

/// Width and height an image header claims, read before decoding, so a header claiming
/// 100000 x 100000 is refused before anything that size is allocated. {0, 0}: unknown.
std::array<uint32_t, 2> claimed_size(const std::string& b) {
  if (b.size() >= 24 && is_png(b) && b.compare(12, 4, "IHDR") == 0)
    return {big_endian(b, 16, 4), big_endian(b, 20, 4)};
  if (b.size() >= 8) return tiff_size(b);
  return {0, 0};
}

void check_image_size(const std::string& name, uint64_t width, uint64_t height) {
  if (width < 1 || height < 1 || width > uint64_t(kMaxImageSide) || height > uint64_t(kMaxImageSide))
    throw InputError(name + ": image is " + std::to_string(width) + "x" + std::to_string(height) +
                     "; images may be at most " + std::to_string(kMaxImageSide) + " px on a side");
}

}  // namespace

cv::Mat1f read_depth_image(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (!std::filesystem::exists(path)) throw InputError(name + ": depth image not found");
  const std::string bytes = read_file(path);  // regular file, size bounded
  const std::array<uint32_t, 2> claimed = claimed_size(bytes);
  if (claimed[0] == 0 && claimed[1] == 0)
    throw InputError(name + ": not a readable depth image (PNG or TIFF)");
  check_image_size(name, claimed[0], claimed[1]);
  const cv::Mat raw = is_png(bytes) ? image_codecs::decode_png(bytes, name) : image_codecs::decode_tiff(bytes, name);
  check_image_size(name, uint64_t(raw.cols), uint64_t(raw.rows));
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
    ok = image_codecs::write_tiff(temporary, depth_m);
  } else {
    cv::Mat_<uint16_t> mm(depth_m.rows, depth_m.cols);
    for (int r = 0; r < depth_m.rows; ++r)
      for (int c = 0; c < depth_m.cols; ++c) {
        const float m = depth_m(r, c);
        mm(r, c) = (std::isfinite(m) && m > 0) ? uint16_t(std::lround(std::min(m * 1000.0f, 65535.0f))) : 0;
      }
    ok = image_codecs::write_png(temporary, mm);
  }
  if (!ok) throw std::runtime_error("cannot write " + path.string());
  commit_temporary(temporary, path);
}

void write_image(const std::filesystem::path& path, const cv::Mat& image) {
  const std::filesystem::path temporary = temporary_beside(path);
  if (!image_codecs::write_png(temporary, image)) throw std::runtime_error("cannot write " + path.string());
  commit_temporary(temporary, path);
}

}  // namespace clothloop
