// Depth images on disk: 16-bit PNG in millimetres (0 = no reading, the Kinect/ROS
// convention) and float32 TIFF in metres. In memory: cv::Mat1f in metres, NaN = no reading.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>

namespace clothloop {

/// Reads a depth image (.png: 16-bit mm; .tif/.tiff: float32 m). Throws InputError naming the
/// file for an unreadable, empty, 8-bit, or reading-free image.
cv::Mat1f read_depth_image(const std::filesystem::path& path);

/// Writes depth (m, NaN = none) as 16-bit PNG in mm (rounded; 0 = none) or float32 TIFF in m,
/// chosen by the extension; atomic.
void write_depth_image(const std::filesystem::path& path, const cv::Mat1f& depth_m);

/// Writes an 8-bit BGR or grey image as PNG (whatever the extension), atomically.
void write_image(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace clothloop
