// Depth and colour images on disk (core/include/clothloop/core/depth_image.h, read and written
// with libpng and libtiff): round trips are exact, files of other tools (here OpenCV's codecs)
// read the same, what we write reads the same in other tools, and damaged files are refused
// naming the file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "clothloop/core/depth_image.h"
#include "clothloop/core/errors.h"
#include "support/temp_dir.h"

namespace clothloop {
namespace {

namespace fs = std::filesystem;
using testing::scratch_dir;

/// A depth map of a tilted plane (0.70–0.95 m) with a hole of no readings.
cv::Mat1f tilted_plane(int rows, int cols) {
  cv::Mat1f depth(rows, cols);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      depth(r, c) = (r > 10 && r < 20 && c > 5 && c < 15) ? NAN : 0.70f + 0.25f * float(r * cols + c) / float(rows * cols);
  return depth;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

TEST(ImageFiles, TiffDepthRoundTripsBitForBitAndPngToTheMillimetre) {
  const fs::path dir = scratch_dir();
  const cv::Mat1f depth = tilted_plane(48, 64);
  write_depth_image(dir / "d.tif", depth);
  write_depth_image(dir / "d.png", depth);
  const cv::Mat1f tiff = read_depth_image(dir / "d.tif"), png = read_depth_image(dir / "d.png");
  ASSERT_EQ(tiff.size(), depth.size());
  ASSERT_EQ(png.size(), depth.size());
  for (int r = 0; r < depth.rows; ++r)
    for (int c = 0; c < depth.cols; ++c) {
      if (std::isnan(depth(r, c))) {
        EXPECT_TRUE(std::isnan(tiff(r, c)) && std::isnan(png(r, c))) << r << "," << c;
        continue;
      }
      EXPECT_EQ(tiff(r, c), depth(r, c)) << r << "," << c;
      EXPECT_EQ(png(r, c), float(std::lround(depth(r, c) * 1000.0f)) * 0.001f) << r << "," << c;
    }
}

TEST(ImageFiles, OtherToolsReadWhatWeWriteAndWeReadWhatTheyWrite) {
  const fs::path dir = scratch_dir();
  const cv::Mat1f depth = tilted_plane(30, 40);
  write_depth_image(dir / "ours.png", depth);
  write_depth_image(dir / "ours.tif", depth);
  cv::Mat3b colour(30, 40);
  for (int r = 0; r < colour.rows; ++r)
    for (int c = 0; c < colour.cols; ++c) colour(r, c) = cv::Vec3b(uchar(r * 8), uchar(c * 6), uchar(255 - r - c));
  write_image(dir / "ours_colour.png", colour);
  const cv::Mat their_png = cv::imread((dir / "ours.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat their_tiff = cv::imread((dir / "ours.tif").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat their_colour = cv::imread((dir / "ours_colour.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(their_png.type(), CV_16UC1);
  ASSERT_EQ(their_tiff.type(), CV_32FC1);
  ASSERT_EQ(their_colour.type(), CV_8UC3);
  EXPECT_EQ(their_png.at<uint16_t>(2, 3), uint16_t(std::lround(depth(2, 3) * 1000.0f)));
  EXPECT_EQ(their_png.at<uint16_t>(15, 10), 0) << "no reading is 0 mm";
  EXPECT_EQ(their_tiff.at<float>(29, 39), depth(29, 39));
  EXPECT_EQ(cv::norm(their_colour, colour, cv::NORM_INF), 0) << "BGR order kept";

  // Theirs: a 16-bit PNG, and a float TIFF (compressed, as OpenCV writes it by default).
  cv::Mat1w mm(30, 40);
  for (int r = 0; r < 30; ++r)
    for (int c = 0; c < 40; ++c) mm(r, c) = uint16_t(700 + r * 40 + c);
  ASSERT_TRUE(cv::imwrite((dir / "theirs.png").string(), mm));
  ASSERT_TRUE(cv::imwrite((dir / "theirs.tif").string(), depth));
  const cv::Mat1f from_png = read_depth_image(dir / "theirs.png"), from_tiff = read_depth_image(dir / "theirs.tif");
  EXPECT_EQ(from_png(29, 39), float(mm(29, 39)) * 0.001f);
  EXPECT_EQ(from_tiff(0, 0), depth(0, 0));
  EXPECT_TRUE(std::isnan(from_tiff(15, 10)));
}

/// The InputError message of reading `path`, or "" if there was none.
std::string refusal(const fs::path& path) {
  try {
    read_depth_image(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ImageFiles, DamagedOrUnsuitableFilesAreRefusedNamingTheFile) {
  const fs::path dir = scratch_dir();
  write_depth_image(dir / "good.png", tilted_plane(40, 40));
  write_depth_image(dir / "good.tif", tilted_plane(40, 40));
  const std::string png = read_bytes(dir / "good.png"), tiff = read_bytes(dir / "good.tif");
  // A PNG whose compressed data is flipped (its checksum no longer matches) or cut short.
  std::string flipped = png;
  for (size_t k = 60; k < 80 && k < flipped.size(); ++k) flipped[k] = char(~flipped[k]);
  write_bytes(dir / "flipped.png", flipped);
  write_bytes(dir / "short.png", png.substr(0, png.size() / 2));
  write_bytes(dir / "short.tif", tiff.substr(0, tiff.size() / 2));
  for (const char* name : {"flipped.png", "short.png", "short.tif"}) {
    const std::string message = refusal(dir / name);
    EXPECT_NE(message.find(name), std::string::npos) << message;
    EXPECT_NE(message.find("not a readable"), std::string::npos) << message;
  }
  // Readable, but not depth: colour and 8-bit grey.
  ASSERT_TRUE(cv::imwrite((dir / "colour.png").string(), cv::Mat3b(8, 8, cv::Vec3b(1, 2, 3))));
  ASSERT_TRUE(cv::imwrite((dir / "grey8.png").string(), cv::Mat1b(8, 8, uchar(7))));
  EXPECT_NE(refusal(dir / "colour.png").find("one channel, found 3"), std::string::npos) << refusal(dir / "colour.png");
  EXPECT_NE(refusal(dir / "grey8.png").find("8-bit"), std::string::npos) << refusal(dir / "grey8.png");
}

}  // namespace
}  // namespace clothloop
