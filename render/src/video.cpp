#include "clothloop/render/video.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "clothloop/core/files.h"

namespace clothloop {

struct VideoRecorder::Writer {
  cv::VideoWriter writer;
};

VideoRecorder::VideoRecorder(const std::filesystem::path& path, double fps, cv::Size frame_size)
    : writer_(std::make_unique<Writer>()), path_(path), size_(frame_size) {
  if (!(fps > 0) || frame_size.width < 1 || frame_size.height < 1)
    throw std::invalid_argument("video " + path.string() + ": fps and frame size must be positive");
  // 4:2:0 chroma subsampling needs even sizes; odd frames get one black row/column.
  encoded_size_ = {frame_size.width + frame_size.width % 2, frame_size.height + frame_size.height % 2};
  temporary_ = temporary_beside(path);  // keeps the .mp4 extension: FFmpeg picks the container by it
  for (const char* codec : {"avc1", "mp4v"}) {
    const int fourcc = cv::VideoWriter::fourcc(codec[0], codec[1], codec[2], codec[3]);
    if (writer_->writer.open(temporary_.string(), cv::CAP_FFMPEG, fourcc, fps, encoded_size_, true)) {
      codec_ = codec;
      break;
    }
  }
  if (codec_.empty())
    throw std::runtime_error("video " + path.string() + ": no MP4 encoder (avc1, mp4v) could be opened");
  if (codec_ != "avc1")
    spdlog::warn("H.264 encoding is unavailable in OpenCV/FFmpeg; {} uses MPEG-4 part 2 (mp4v)",
                 path.string());
}

VideoRecorder::~VideoRecorder() {
  if (finished_) return;
  writer_->writer.release();
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void VideoRecorder::add_frame(const cv::Mat3b& frame) {
  if (finished_) throw std::logic_error("video " + path_.string() + ": frame added after finish()");
  if (frame.size() != size_)
    throw std::invalid_argument("video " + path_.string() + ": frame is " + std::to_string(frame.cols) +
                                "x" + std::to_string(frame.rows) + ", expected " +
                                std::to_string(size_.width) + "x" + std::to_string(size_.height));
  if (encoded_size_ == size_) {
    writer_->writer.write(frame);
  } else {
    cv::Mat3b padded;
    cv::copyMakeBorder(frame, padded, 0, encoded_size_.height - size_.height, 0,
                       encoded_size_.width - size_.width, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
    writer_->writer.write(padded);
  }
  ++frames_;
}

void VideoRecorder::finish() {
  if (finished_) return;
  writer_->writer.release();
  finished_ = true;
  commit_temporary(temporary_, path_);
}

cv::Mat3b side_by_side(const cv::Mat3b& left, const cv::Mat3b& middle, const cv::Mat3b& right) {
  if (left.empty()) throw std::invalid_argument("side_by_side: the first panel is empty");
  const int height = left.rows;
  std::vector<cv::Mat> panels{left};
  for (const cv::Mat3b* panel : {&middle, &right}) {
    if (panel->empty()) continue;
    if (panel->rows == height) {
      panels.push_back(*panel);
    } else {
      cv::Mat scaled;
      const int width = std::max(1, int(std::lround(double(panel->cols) * height / panel->rows)));
      cv::resize(*panel, scaled, cv::Size(width, height), 0, 0, cv::INTER_AREA);
      panels.push_back(scaled);
    }
  }
  cv::Mat joined;
  cv::hconcat(panels, joined);
  return joined;
}

int FrameClock::frames_due(double time_s) {
  if (!(fps > 0)) throw std::invalid_argument("FrameClock: fps must be positive");
  int due = 0;
  // A small tolerance so a step landing on the frame time up to rounding still counts.
  const double period = 1.0 / fps, tolerance = 1e-9;
  while (time_s + tolerance >= next_due_s) {
    ++due;
    next_due_s += period;
  }
  return due;
}

}  // namespace clothloop
