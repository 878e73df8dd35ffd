#include "clothloop/render/video.h"

#include <cstdint>  // before x264.h, which needs it
#include <x264.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "clothloop/core/files.h"
#include "mp4_file.h"

namespace clothloop {

// An MP4 of H.264: each frame converted from BGR to YUV 4:2:0 (BT.601, limited range) by
// OpenCV, encoded by libx264 and appended to an Mp4File (mp4_file.h), our own writer of the
// one-track file. Not FFmpeg's libavformat and libavcodec: linking them loads 134 shared
// libraries (every codec, network protocol and demuxer of Debian's FFmpeg), 27 MB resident in
// every process before anything is encoded, against 1.5 MB for libx264
// (docs/performance.md "Peak memory of `clothloop run`", session 17).
namespace {
// The frame rates an MP4 of timescale fps × 1000 (mp4_file.h) can hold in 32 bits.
constexpr double kMinFps = 0.001, kMaxFps = 1e6;
}  // namespace

struct VideoRecorder::Writer {
  x264_t* encoder = nullptr;
  x264_picture_t picture{};
  cv::Mat1b yuv;  // the I420 planes of the frame being encoded
  std::unique_ptr<render_detail::Mp4File> file;
  std::string path;

  ~Writer() {
    if (encoder) x264_encoder_close(encoder);
  }

  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error("video " + path + ": " + what); }

  /// Writes the access unit x264 returned (`size` bytes of length-prefixed NAL units, which
  /// x264 lays out one after the other from nals[0]).
  void write(const x264_nal_t* nals, int size, const x264_picture_t& out) {
    if (size < 0) fail("encoding a frame failed");
    if (size > 0) file->add_sample(nals[0].p_payload, size_t(size), out.b_keyframe != 0);
  }
};

VideoRecorder::VideoRecorder(const std::filesystem::path& path, double fps, cv::Size frame_size)
    : writer_(std::make_unique<Writer>()), path_(path), size_(frame_size), fps_(fps) {
  if (!(fps >= kMinFps && fps <= kMaxFps) || frame_size.width < 1 || frame_size.height < 1 ||
      frame_size.width > 0xFFFE || frame_size.height > 0xFFFE)
    throw std::invalid_argument("video " + path.string() + ": fps must be in [0.001, 1e6] and the frame size in [1, 65534]");
  // 4:2:0 chroma subsampling needs even sizes; odd frames get one black row/column.
  encoded_size_ = {frame_size.width + frame_size.width % 2, frame_size.height + frame_size.height % 2};
  temporary_ = temporary_beside(path);
  try {
    open();
  } catch (...) {
    writer_.reset();
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
    throw;
  }
}

void VideoRecorder::open() {
  Writer& w = *writer_;
  w.path = path_.string();
  x264_param_t param;
  if (x264_param_default_preset(&param, "medium", nullptr) < 0) w.fail("libx264 has no preset 'medium'");
  param.i_log_level = X264_LOG_ERROR;
  param.i_csp = X264_CSP_I420;
  param.i_width = encoded_size_.width;
  param.i_height = encoded_size_.height;
  // A constant rate in thousandths of a frame per second, as the MP4's timescale (mp4_file.h).
  param.i_fps_num = uint32_t(std::lround(fps_ * 1000.0));
  param.i_fps_den = 1000;
  param.i_timebase_num = param.i_fps_den;
  param.i_timebase_den = param.i_fps_num;
  param.b_vfr_input = 0;
  param.i_keyint_max = 12;  // a key frame every 12: a player seeks to any moment quickly
  param.i_bframe = 0;       // no reordering: samples are in display order, no composition times
  param.b_annexb = 0;       // NAL units with 4-byte lengths, as MP4 samples hold them
  param.b_repeat_headers = 0;  // the parameter sets go once into the file's 'avcC'
  // Memory: libx264 holds a full frame (planes, half-pel planes, motion data: about 1.2 MB at
  // the episode's 960 × 240) per frame thread, look-ahead frame and reference. Its defaults
  // (about 3 threads, 12 frames of look-ahead after the key-frame cap, 3 references) took
  // 29 MB for the episode video; one thread, 2 frames of look-ahead and 2 references take
  // 12.5 MB. That costs 2.5 dB of PSNR at the same CRF, so the CRF is 21 instead of 23: 48.9
  // against 49.8 dB, at 226 against 232 kbit/s (docs/performance.md "Peak memory").
  param.i_threads = 1;
  param.rc.i_lookahead = 2;
  param.i_frame_reference = 2;
  param.rc.f_rf_constant = 21;
  if (x264_param_apply_profile(&param, "high") < 0) w.fail("libx264 cannot encode H.264 High profile");
  w.encoder = x264_encoder_open(&param);
  if (!w.encoder) w.fail("libx264 could not be opened for " + std::to_string(encoded_size_.width) + "x" +
                         std::to_string(encoded_size_.height) + " frames");
  x264_nal_t* nals = nullptr;
  int count = 0;
  if (x264_encoder_headers(w.encoder, &nals, &count) < 0) w.fail("libx264 gave no stream headers");
  render_detail::H264Parameters parameters;
  for (int i = 0; i < count; ++i) {
    // Without Annex B each payload starts with its 4-byte length; the 'avcC' wants the unit alone.
    const std::vector<uint8_t> unit(nals[i].p_payload + 4, nals[i].p_payload + nals[i].i_payload);
    if (nals[i].i_type == NAL_SPS) parameters.sps = unit;
    if (nals[i].i_type == NAL_PPS) parameters.pps = unit;
  }
  w.file = std::make_unique<render_detail::Mp4File>(temporary_, encoded_size_.width, encoded_size_.height, fps_,
                                                    std::move(parameters));
  codec_ = "avc1";
  x264_picture_init(&w.picture);
  w.picture.img.i_csp = X264_CSP_I420;
  w.picture.img.i_plane = 3;
  w.yuv.create(encoded_size_.height * 3 / 2, encoded_size_.width);
  const int luma = encoded_size_.width * encoded_size_.height;
  w.picture.img.plane[0] = w.yuv.data;
  w.picture.img.plane[1] = w.yuv.data + luma;
  w.picture.img.plane[2] = w.yuv.data + luma + luma / 4;
  w.picture.img.i_stride[0] = encoded_size_.width;
  w.picture.img.i_stride[1] = w.picture.img.i_stride[2] = encoded_size_.width / 2;
}

VideoRecorder::~VideoRecorder() {
  if (finished_ || !writer_) return;
  writer_.reset();  // closes the file without its index
  std::error_code ignored;
  std::filesystem::remove(temporary_, ignored);
}

void VideoRecorder::add_frame(const cv::Mat3b& frame) {
  if (finished_) throw std::logic_error("video " + path_.string() + ": frame added after finish()");
  if (frame.size() != size_)
    throw std::invalid_argument("video " + path_.string() + ": frame is " + std::to_string(frame.cols) +
                                "x" + std::to_string(frame.rows) + ", expected " +
                                std::to_string(size_.width) + "x" + std::to_string(size_.height));
  cv::Mat3b padded = frame;
  if (encoded_size_ != size_)
    cv::copyMakeBorder(frame, padded, 0, encoded_size_.height - size_.height, 0,
                       encoded_size_.width - size_.width, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  Writer& w = *writer_;
  cv::cvtColor(padded, w.yuv, cv::COLOR_BGR2YUV_I420);  // into the planes the picture points at
  if (w.yuv.data != w.picture.img.plane[0]) w.fail("the frame buffer moved");
  w.picture.i_pts = frames_;
  x264_nal_t* nals = nullptr;
  int count = 0;
  x264_picture_t out;
  const int size = x264_encoder_encode(w.encoder, &nals, &count, &w.picture, &out);
  w.write(nals, size, out);
  ++frames_;
}

void VideoRecorder::finish() {
  if (finished_) return;
  Writer& w = *writer_;
  while (x264_encoder_delayed_frames(w.encoder) > 0) {  // the frames still in the look-ahead
    x264_nal_t* nals = nullptr;
    int count = 0;
    x264_picture_t out;
    const int size = x264_encoder_encode(w.encoder, &nals, &count, nullptr, &out);
    w.write(nals, size, out);
  }
  w.file->finish();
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
