// An MP4 file (ISO/IEC 14496-12 and -15) holding one H.264 video track, written as the samples
// come: the header, then every sample appended to the media data, then the index at finish().
// Private to clothloop_render; VideoRecorder (video.h) feeds it libx264's output.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace clothloop::render_detail {

/// The stream parameters an MP4's decoder configuration ('avcC') carries: H.264's sequence and
/// picture parameter sets, as NAL units without start codes or length prefixes.
struct H264Parameters {
  std::vector<uint8_t> sps, pps;
};

/// Writes `path` as: 'ftyp', 'mdat' (the samples, as they are added), 'moov' (the index,
/// written by finish()). Only the samples' sizes and key flags are kept in memory (8 bytes a
/// frame), never their data. Each sample is one frame in display order (no B-frames), its NAL
/// units each prefixed by its 4-byte big-endian length. Throws std::runtime_error naming the
/// file when it cannot be written.
class Mp4File {
 public:
  /// `width` × `height` pixels, `fps` frames per second (a constant frame rate; the file's
  /// timescale is fps × 1000, so rates with three decimals are exact).
  Mp4File(const std::filesystem::path& path, int width, int height, double fps, H264Parameters parameters);
  ~Mp4File();
  Mp4File(const Mp4File&) = delete;
  Mp4File& operator=(const Mp4File&) = delete;

  /// Appends one frame's access unit (length-prefixed NAL units); `key` for an IDR frame.
  void add_sample(const uint8_t* data, size_t size, bool key);
  /// Writes the index and closes the file.
  void finish();

 private:
  void write(const std::vector<uint8_t>& bytes);
  void fail(const std::string& what) const;
  std::vector<uint8_t> movie_box() const;

  std::string path_;
  std::FILE* file_ = nullptr;
  int width_, height_;
  uint32_t timescale_, sample_duration_;
  H264Parameters parameters_;
  uint64_t media_start_ = 0;  // file offset of the mdat box's header
  uint64_t media_bytes_ = 0;  // sample data written so far
  std::vector<uint32_t> sample_sizes_;
  std::vector<uint32_t> key_samples_;  // 1-based sample numbers, as 'stss' counts them
};

}  // namespace clothloop::render_detail
