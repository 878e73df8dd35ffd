// Videos of episodes: MP4 files built frame by frame, and helpers to compose and time frames.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

namespace clothloop {

/// Writes an MP4 video of H.264 ('avc1', encoded by libx264 at its default quality, a key frame
/// every 12 frames, no B-frames), each frame converted from BGR to YUV 4:2:0. The file is written under a temporary name beside `path` and renamed by finish(), so an
/// interrupted run never leaves a half-written video; a recorder destroyed without finish()
/// deletes its temporary file. Frames must all have the size given at construction;
/// odd widths or heights are padded by one black pixel (H.264 4:2:0 needs even sizes).
class VideoRecorder {
 public:
  /// Throws std::runtime_error if libx264 cannot be opened or the file cannot be written (both
  /// naming the file), std::invalid_argument for an fps outside [0.001, 10⁶] or a frame side
  /// outside [1, 65534].
  VideoRecorder(const std::filesystem::path& path, double fps, cv::Size frame_size);
  ~VideoRecorder();
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  /// Appends one BGR frame. Throws std::invalid_argument if its size is not frame_size().
  void add_frame(const cv::Mat3b& frame);
  /// Closes the file and moves it to its final path. Further frames are refused.
  void finish();

  int frame_count() const { return frames_; }
  cv::Size frame_size() const { return size_; }
  /// The codec in use: "avc1" (H.264).
  const std::string& codec() const { return codec_; }

 private:
  struct Writer;
  void open();  // the encoder, the stream and the file's header
  std::unique_ptr<Writer> writer_;
  std::filesystem::path path_, temporary_;
  cv::Size size_, encoded_size_;
  double fps_;
  std::string codec_;
  int frames_ = 0;
  bool finished_ = false;
};

/// One frame from three panels side by side (e.g. RGB | depth colour map | overlay). Panels
/// are scaled to the height of the first, keeping their aspect ratio.
cv::Mat3b side_by_side(const cv::Mat3b& left, const cv::Mat3b& middle, const cv::Mat3b& right);

/// Samples a simulation at a fixed video rate: frames are due at simulated times
/// 0, 1/fps, 2/fps, … Call frames_due() after every simulation step.
struct FrameClock {
  double fps = 30.0;        ///< frames per second of simulated time
  double next_due_s = 0.0;  ///< simulated time of the next frame (s)

  /// How many frames are due at simulated time `time_s` (s): 0 most of the time, 1 when the
  /// next frame time is reached, more if the simulation jumped past several frame times
  /// (repeat the current image so the video keeps real-time pace). Advances the clock.
  int frames_due(double time_s);
};

}  // namespace clothloop
