// Videos decode with the expected frame count and size; no half-written file is left behind.
#include "clothloop/render/video.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/videoio.hpp>

namespace clothloop {
namespace {

namespace fs = std::filesystem;

// Removes this process's scratch folder when the test program ends.
struct ScratchCleanup {
  ~ScratchCleanup() {
    std::error_code ignored;
    fs::remove_all(fs::temp_directory_path() / ("clothloop_render_test_" + std::to_string(::getpid())), ignored);
  }
} scratch_cleanup;

fs::path scratch_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("clothloop_render_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

cv::Mat3b test_frame(cv::Size size, int index) {
  cv::Mat3b frame(size, cv::Vec3b(40, 40, 40));
  // A bright square that moves: frames differ, so the encoder cannot merge them.
  frame(cv::Rect((index * 7) % (size.width - 16), size.height / 3, 16, 16)).setTo(cv::Vec3b(255, 200, 50));
  return frame;
}

TEST(VideoRecorder, WritesAnMp4ThatDecodesWithTheExpectedFramesAndSize) {
  const fs::path path = scratch_dir("video") / "episode.mp4";
  const cv::Size size(320, 240);
  {
    VideoRecorder video(path, 25.0, size);
    EXPECT_EQ(video.codec(), "avc1");
    for (int i = 0; i < 17; ++i) video.add_frame(test_frame(size, i));
    EXPECT_FALSE(fs::exists(path));  // still under its temporary name
    video.finish();
    EXPECT_EQ(video.frame_count(), 17);
  }
  ASSERT_TRUE(fs::exists(path));
  cv::VideoCapture capture(path.string());
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat decoded;
  while (capture.read(decoded)) {
    EXPECT_EQ(decoded.size(), size);
    ++frames;
  }
  EXPECT_EQ(frames, 17);
  EXPECT_EQ(fs::directory_iterator(path.parent_path())->path(), path);  // no temporary left
}

TEST(VideoRecorder, PadsOddSizesAndRejectsWrongFrames) {
  const fs::path path = scratch_dir("odd") / "odd.mp4";
  const cv::Size size(161, 121);
  VideoRecorder video(path, 10.0, size);
  EXPECT_THROW(video.add_frame(cv::Mat3b(120, 160)), std::invalid_argument);
  for (int i = 0; i < 5; ++i) video.add_frame(test_frame(size, i));
  video.finish();
  cv::VideoCapture capture(path.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_EQ(int(capture.get(cv::CAP_PROP_FRAME_WIDTH)), 162);
  EXPECT_EQ(int(capture.get(cv::CAP_PROP_FRAME_HEIGHT)), 122);
  int frames = 0;
  for (cv::Mat decoded; capture.read(decoded);) ++frames;
  EXPECT_EQ(frames, 5);
}

TEST(VideoRecorder, DecodesToTheColoursAndFrameRateThatWereEncoded) {
  // The colour conversion (BGR → YUV 4:2:0 → BGR again in the decoder) and the file's timing:
  // a wrong plane order or chroma layout would tint the square, a wrong timescale the rate.
  const fs::path path = scratch_dir("colours") / "colours.mp4";
  const cv::Size size(320, 240);
  const int count = 30;
  {
    VideoRecorder video(path, 20.0, size);
    for (int i = 0; i < count; ++i) video.add_frame(test_frame(size, i));
    video.finish();
  }
  cv::VideoCapture capture(path.string());
  ASSERT_TRUE(capture.isOpened());
  EXPECT_NEAR(capture.get(cv::CAP_PROP_FPS), 20.0, 1e-6);
  EXPECT_EQ(int(capture.get(cv::CAP_PROP_FRAME_COUNT)), count);
  int frames = 0;
  for (cv::Mat3b decoded; capture.read(decoded); ++frames) {
    const cv::Point centre((frames * 7) % (size.width - 16) + 8, size.height / 3 + 8);
    const cv::Vec3b square = decoded(centre), background = decoded(size.height - 10, 10);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(square[c], test_frame(size, frames)(centre)[c], 16) << "frame " << frames << ", channel " << c;
      EXPECT_NEAR(background[c], 40, 6) << "frame " << frames << ", channel " << c;
    }
  }
  EXPECT_EQ(frames, count);
}

TEST(VideoRecorder, AFileThatCannotBeWrittenIsAnErrorNamingIt) {
  // Its folder is a regular file, so neither the folder nor the file can be made.
  const fs::path blocker = scratch_dir("unwritable") / "no_such_folder";
  std::ofstream(blocker) << "a file, not a folder";
  const fs::path path = blocker / "video.mp4";
  try {
    VideoRecorder video(path, 10.0, {64, 48});
    FAIL() << "no error for " << path;
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("no_such_folder"), std::string::npos) << error.what();
  }
  // The folder exists, but a folder stands where the video's temporary file would go.
  const fs::path dir = scratch_dir("occupied");
  fs::create_directory(dir / (".video.tmp" + std::to_string(::getpid()) + ".mp4"));
  try {
    VideoRecorder video(dir / "video.mp4", 10.0, {64, 48});
    FAIL() << "no error for " << dir / "video.mp4";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("occupied"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("cannot open"), std::string::npos) << error.what();
  }
}

TEST(VideoRecorder, RejectsRatesAndSizesAnMp4CannotHold) {
  const fs::path dir = scratch_dir("bad_arguments");
  for (const double fps : {0.0, -5.0, 0.0005, 2e6, std::nan("")})
    EXPECT_THROW(VideoRecorder(dir / "bad.mp4", fps, {64, 48}), std::invalid_argument) << fps;
  EXPECT_THROW(VideoRecorder(dir / "bad.mp4", 10.0, {0, 48}), std::invalid_argument);
  EXPECT_THROW(VideoRecorder(dir / "bad.mp4", 10.0, {70000, 48}), std::invalid_argument);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(VideoRecorder, AbandonedRecordingLeavesNoFile) {
  const fs::path dir = scratch_dir("abandoned");
  {
    VideoRecorder video(dir / "never.mp4", 10.0, {64, 48});
    video.add_frame(test_frame({64, 48}, 0));
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(SideBySide, ScalesPanelsToTheFirstHeight) {
  const cv::Mat3b a(100, 120, cv::Vec3b(255, 0, 0)), b(50, 40, cv::Vec3b(0, 255, 0)), c(100, 60, cv::Vec3b(0, 0, 255));
  const cv::Mat3b panel = side_by_side(a, b, c);
  ASSERT_EQ(panel.size(), cv::Size(120 + 80 + 60, 100));
  EXPECT_EQ(panel(50, 10), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(panel(50, 160), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(panel(50, 230), cv::Vec3b(0, 0, 255));
}

TEST(FrameClock, EmitsFramesAtTheVideoRateOfSimulatedTime) {
  FrameClock clock{30.0};
  const double dt = 1.0 / 240.0;
  int frames = 0;
  for (int step = 0; step <= 240; ++step) frames += clock.frames_due(step * dt);  // t = 0 … 1 s
  EXPECT_EQ(frames, 31);  // t = 0, 1/30, …, 30/30
  FrameClock jumpy{10.0};
  EXPECT_EQ(jumpy.frames_due(0.0), 1);
  EXPECT_EQ(jumpy.frames_due(0.05), 0);
  EXPECT_EQ(jumpy.frames_due(0.35), 3);  // 0.1, 0.2, 0.3 were skipped over
}

}  // namespace
}  // namespace clothloop
