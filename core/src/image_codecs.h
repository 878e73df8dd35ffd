// PNG and TIFF files through libpng and libtiff (Debian's), for clothloop_image_io.
//
// Why not OpenCV's imgcodecs: Debian builds it with GDAL and its chain of libraries (poppler,
// proj, HDF4, netCDF, xerces, ...), about 40 MB resident and 0.2 s of start-up in every process
// that links it, for the two formats clothloop reads and writes (docs/performance.md "Peak
// memory of `clothloop run`").
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace clothloop::image_codecs {

/// Decodes a whole PNG file's bytes: 8- or 16-bit, 1–4 channels (grey, grey + alpha, BGR,
/// BGRA; palettes and bit depths below 8 expanded to 8 bits). Throws InputError naming `name`
/// for a damaged or truncated file.
cv::Mat decode_png(const std::string& bytes, const std::string& name);

/// Decodes a TIFF file's first image: 8-, 16-bit unsigned or 32-bit float samples, 1–4 per
/// pixel, interleaved, in strips. Throws InputError naming `name` otherwise.
cv::Mat decode_tiff(const std::string& bytes, const std::string& name);

/// Writes an 8-bit grey (CV_8UC1), 8-bit BGR (CV_8UC3) or 16-bit grey (CV_16UC1) PNG. False if
/// the file cannot be written.
bool write_png(const std::filesystem::path& path, const cv::Mat& image);

/// Writes a float32 single-channel TIFF (CV_32FC1), uncompressed. False if it cannot be written.
bool write_tiff(const std::filesystem::path& path, const cv::Mat1f& image);

}  // namespace clothloop::image_codecs
