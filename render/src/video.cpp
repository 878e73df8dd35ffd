#include "clothloop/render/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libswscale/swscale.h>
}

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>
#include <stdexcept>

#include "clothloop/core/files.h"

namespace clothloop {

// An MP4 through FFmpeg's libraries (Debian's): the frames converted from BGR to YUV 4:2:0 by
// libswscale, encoded by libx264 (H.264) or, without it, FFmpeg's MPEG-4 part 2 encoder, and
// muxed by libavformat. Not OpenCV's videoio: Debian builds it on imgcodecs and its GDAL chain
// (core/src/image_codecs.h).
struct VideoRecorder::Writer {
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  SwsContext* convert = nullptr;
  std::string path;

  ~Writer() {
    sws_freeContext(convert);
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format && format->pb) avio_closep(&format->pb);
    avformat_free_context(format);
  }

  void check(int result, const char* what) const {
    if (result >= 0) return;
    char message[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(result, message, sizeof message);
    throw std::runtime_error("video " + path + ": " + what + ": " + message);
  }

  /// Opens `encoder` for frames of `size` at `fps`; false if it cannot be opened.
  bool open_codec(const AVCodec* encoder, cv::Size size, double fps) {
    avcodec_free_context(&codec);
    codec = avcodec_alloc_context3(encoder);
    if (!codec) return false;
    const AVRational rate = av_d2q(fps, 100000);
    codec->width = size.width;
    codec->height = size.height;
    codec->pix_fmt = AV_PIX_FMT_YUV420P;
    codec->framerate = rate;
    codec->time_base = av_inv_q(rate);
    codec->gop_size = 12;
    codec->max_b_frames = 0;  // no reordering: packets leave the encoder in display order
    if (encoder->id == AV_CODEC_ID_MPEG4) codec->bit_rate = 4'000'000;  // libx264 keeps its default quality
    if (format->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    return avcodec_open2(codec, encoder, nullptr) >= 0;
  }

  /// Sends `input` (null: the end) to the encoder and writes every packet it returns.
  void encode(AVFrame* input) {
    check(avcodec_send_frame(codec, input), "encoding a frame");
    while (true) {
      const int received = avcodec_receive_packet(codec, packet);
      if (received == AVERROR(EAGAIN) || received == AVERROR_EOF) return;
      check(received, "encoding a frame");
      if (packet->duration == 0) packet->duration = 1;  // one frame: players count the frames by it
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      check(av_interleaved_write_frame(format, packet), "writing a frame");
    }
  }
};

VideoRecorder::VideoRecorder(const std::filesystem::path& path, double fps, cv::Size frame_size)
    : writer_(std::make_unique<Writer>()), path_(path), size_(frame_size), fps_(fps) {
  if (!(fps > 0) || frame_size.width < 1 || frame_size.height < 1)
    throw std::invalid_argument("video " + path.string() + ": fps and frame size must be positive");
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
  av_log_set_level(AV_LOG_ERROR);  // libx264 and the muxer report their settings otherwise
  w.check(avformat_alloc_output_context2(&w.format, nullptr, "mp4", temporary_.c_str()), "no MP4 muxer");
  const std::pair<const char*, const char*> encoders[] = {{"avc1", "libx264"}, {"mp4v", "mpeg4"}};
  for (const auto& [fourcc, name] : encoders) {
    const AVCodec* encoder = avcodec_find_encoder_by_name(name);
    if (encoder && w.open_codec(encoder, encoded_size_, fps_)) {
      codec_ = fourcc;
      break;
    }
  }
  if (codec_.empty())
    throw std::runtime_error("video " + path_.string() + ": no MP4 encoder (avc1, mp4v) could be opened");
  if (codec_ != "avc1")
    spdlog::warn("H.264 encoding (libx264) is unavailable in FFmpeg; {} uses MPEG-4 part 2 (mp4v)", path_.string());
  w.stream = avformat_new_stream(w.format, nullptr);
  if (!w.stream) throw std::runtime_error("video " + path_.string() + ": cannot add a stream");
  w.stream->time_base = w.codec->time_base;
  w.check(avcodec_parameters_from_context(w.stream->codecpar, w.codec), "stream parameters");
  w.check(avio_open(&w.format->pb, temporary_.c_str(), AVIO_FLAG_WRITE), "cannot open the file");
  w.check(avformat_write_header(w.format, nullptr), "writing the header");
  w.frame = av_frame_alloc();
  w.packet = av_packet_alloc();
  if (!w.frame || !w.packet) throw std::runtime_error("video " + path_.string() + ": out of memory");
  w.frame->format = AV_PIX_FMT_YUV420P;
  w.frame->width = encoded_size_.width;
  w.frame->height = encoded_size_.height;
  w.check(av_frame_get_buffer(w.frame, 0), "frame buffer");
  w.convert = sws_getContext(encoded_size_.width, encoded_size_.height, AV_PIX_FMT_BGR24, encoded_size_.width,
                             encoded_size_.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
  if (!w.convert) throw std::runtime_error("video " + path_.string() + ": no BGR to YUV conversion");
}

VideoRecorder::~VideoRecorder() {
  if (finished_ || !writer_) return;
  writer_.reset();  // closes the file without its trailer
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
  w.check(av_frame_make_writable(w.frame), "frame buffer");
  const uint8_t* source[] = {padded.data};
  const int stride[] = {int(padded.step[0])};
  sws_scale(w.convert, source, stride, 0, padded.rows, w.frame->data, w.frame->linesize);
  w.frame->pts = frames_;
  w.encode(w.frame);
  ++frames_;
}

void VideoRecorder::finish() {
  if (finished_) return;
  Writer& w = *writer_;
  w.encode(nullptr);  // drain the encoder's delayed frames
  w.check(av_write_trailer(w.format), "writing the trailer");
  w.check(avio_closep(&w.format->pb), "closing the file");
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
