#include "mp4_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace clothloop::render_detail {
namespace {

/// Big-endian box bytes, with boxes opened and closed around their contents (ISO/IEC 14496-12
/// §4.2: a box is its 32-bit size, its four-character type, then its fields).
class Boxes {
 public:
  void u8(uint32_t value) { bytes_.push_back(uint8_t(value)); }
  void u16(uint32_t value) { u8(value >> 8), u8(value); }
  void u32(uint32_t value) { u16(value >> 16), u16(value & 0xFFFF); }
  void u64(uint64_t value) { u32(uint32_t(value >> 32)), u32(uint32_t(value)); }
  void type(const char (&fourcc)[5]) { bytes_.insert(bytes_.end(), fourcc, fourcc + 4); }
  void zeros(size_t count) { bytes_.insert(bytes_.end(), count, 0); }
  void data(const std::vector<uint8_t>& more) { bytes_.insert(bytes_.end(), more.begin(), more.end()); }
  /// A full box (§4.2) has a version and 24 bits of flags after its type.
  void version_and_flags(uint32_t version, uint32_t flags) { u32(version << 24 | flags); }
  /// The unit matrix of §8.2.2 (16.16 and 2.30 fixed point).
  void unit_matrix() {
    for (const uint32_t value : {0x00010000u, 0u, 0u, 0u, 0x00010000u, 0u, 0u, 0u, 0x40000000u}) u32(value);
  }

  size_t open(const char (&fourcc)[5]) {
    const size_t start = bytes_.size();
    u32(0);  // the size, set by close()
    type(fourcc);
    return start;
  }
  void close(size_t start) {
    const uint32_t size = uint32_t(bytes_.size() - start);
    for (int i = 0; i < 4; ++i) bytes_[start + size_t(i)] = uint8_t(size >> (24 - 8 * i));
  }

  const std::vector<uint8_t>& bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
};

constexpr size_t kMediaHeaderBytes = 16;  // 'mdat' with a 64-bit size: the file may pass 4 GB

}  // namespace

Mp4File::Mp4File(const std::filesystem::path& path, int width, int height, double fps, H264Parameters parameters)
    : path_(path.string()), width_(width), height_(height), parameters_(std::move(parameters)) {
  const double timescale = std::round(fps * 1000.0);
  if (width < 1 || height < 1 || width > 0xFFFF || height > 0xFFFF || !(timescale >= 1) ||
      !(timescale <= double(std::numeric_limits<uint32_t>::max())))
    throw std::invalid_argument("video " + path_ + ": size or frame rate out of range for MP4");
  if (parameters_.sps.size() < 4 || parameters_.pps.empty() || parameters_.sps.size() > 0xFFFF ||
      parameters_.pps.size() > 0xFFFF)
    throw std::invalid_argument("video " + path_ + ": H.264 parameter sets missing or malformed");
  timescale_ = uint32_t(timescale);
  sample_duration_ = 1000;
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) fail("cannot open the file");
  Boxes header;
  const size_t ftyp = header.open("ftyp");  // §4.3: the brands a reader needs
  header.type("isom");
  header.u32(0x200);
  header.type("isom"), header.type("iso2"), header.type("avc1"), header.type("mp41");
  header.close(ftyp);
  media_start_ = header.bytes().size();
  header.u32(1);  // size 1: the 64-bit size follows the type
  header.type("mdat");
  header.u64(0);  // set by finish()
  write(header.bytes());
}

Mp4File::~Mp4File() {
  if (file_) std::fclose(file_);
}

void Mp4File::fail(const std::string& what) const {
  throw std::runtime_error("video " + path_ + ": " + what + (errno ? std::string(": ") + std::strerror(errno) : ""));
}

void Mp4File::write(const std::vector<uint8_t>& bytes) {
  errno = 0;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) fail("writing failed");
}

void Mp4File::add_sample(const uint8_t* data, size_t size, bool key) {
  if (!file_) throw std::logic_error("video " + path_ + ": sample added after finish()");
  if (size > std::numeric_limits<uint32_t>::max()) throw std::invalid_argument("video " + path_ + ": sample too large");
  errno = 0;
  if (std::fwrite(data, 1, size, file_) != size) fail("writing a frame failed");
  media_bytes_ += size;
  sample_sizes_.push_back(uint32_t(size));
  if (key) key_samples_.push_back(uint32_t(sample_sizes_.size()));
}

std::vector<uint8_t> Mp4File::movie_box() const {
  const uint64_t samples = sample_sizes_.size();
  const uint64_t duration = samples * sample_duration_;
  // Version 1 of the time boxes has 64-bit times; version 0 suffices for 59 hours at 20 fps.
  const uint32_t version = duration > std::numeric_limits<uint32_t>::max() ? 1 : 0;
  const auto times = [&](Boxes& b, uint32_t timescale) {  // creation, modification, timescale, duration
    if (version == 1) b.u64(0), b.u64(0), b.u32(timescale), b.u64(duration);
    else b.u32(0), b.u32(0), b.u32(timescale), b.u32(uint32_t(duration));
  };
  Boxes b;
  const size_t moov = b.open("moov");
  const size_t mvhd = b.open("mvhd");  // §8.2.2
  b.version_and_flags(version, 0);
  times(b, timescale_);
  b.u32(0x00010000);  // rate 1.0
  b.u16(0x0100);      // volume 1.0
  b.zeros(10);
  b.unit_matrix();
  b.zeros(24);  // pre_defined
  b.u32(2);     // next track id
  b.close(mvhd);

  const size_t trak = b.open("trak");
  const size_t tkhd = b.open("tkhd");  // §8.3.2; flags: enabled, in the movie
  b.version_and_flags(version, 3);
  if (version == 1) b.u64(0), b.u64(0), b.u32(1), b.u32(0), b.u64(duration);
  else b.u32(0), b.u32(0), b.u32(1), b.u32(0), b.u32(uint32_t(duration));
  b.zeros(8);
  b.u16(0), b.u16(0), b.u16(0), b.u16(0);  // layer, alternate group, volume, reserved
  b.unit_matrix();
  b.u32(uint32_t(width_) << 16), b.u32(uint32_t(height_) << 16);
  b.close(tkhd);

  const size_t mdia = b.open("mdia");
  const size_t mdhd = b.open("mdhd");  // §8.4.2
  b.version_and_flags(version, 0);
  times(b, timescale_);
  b.u16(0x55C4);  // language "und", packed ISO 639-2/T
  b.u16(0);
  b.close(mdhd);
  const size_t hdlr = b.open("hdlr");  // §8.4.3
  b.version_and_flags(0, 0);
  b.u32(0);
  b.type("vide");
  b.zeros(12);
  for (const char c : std::string("VideoHandler")) b.u8(uint8_t(c));
  b.u8(0);
  b.close(hdlr);

  const size_t minf = b.open("minf");
  const size_t vmhd = b.open("vmhd");  // §12.1.2
  b.version_and_flags(0, 1);
  b.zeros(8);
  b.close(vmhd);
  const size_t dinf = b.open("dinf");  // §8.7.1: the samples are in this file
  const size_t dref = b.open("dref");
  b.version_and_flags(0, 0);
  b.u32(1);
  const size_t url = b.open("url ");
  b.version_and_flags(0, 1);
  b.close(url);
  b.close(dref);
  b.close(dinf);

  const size_t stbl = b.open("stbl");
  const size_t stsd = b.open("stsd");  // §8.5.2
  b.version_and_flags(0, 0);
  b.u32(1);
  const size_t avc1 = b.open("avc1");  // ISO/IEC 14496-15 §5.4.2.1, a visual sample entry
  b.zeros(6);
  b.u16(1);  // data reference index
  b.zeros(16);
  b.u16(uint32_t(width_)), b.u16(uint32_t(height_));
  b.u32(0x00480000), b.u32(0x00480000);  // 72 dpi
  b.u32(0);
  b.u16(1);  // frames per sample
  b.zeros(32);  // compressor name
  b.u16(0x0018), b.u16(0xFFFF);  // depth, pre_defined −1
  const size_t avcc = b.open("avcC");  // 14496-15 §5.3.3.1
  const std::vector<uint8_t>& sps = parameters_.sps;
  b.u8(1), b.u8(sps[1]), b.u8(sps[2]), b.u8(sps[3]);  // version, profile, compatibility, level
  b.u8(0xFC | 3);  // NAL lengths take 4 bytes
  b.u8(0xE0 | 1), b.u16(uint32_t(sps.size())), b.data(sps);
  b.u8(1), b.u16(uint32_t(parameters_.pps.size())), b.data(parameters_.pps);
  if (sps[1] == 100 || sps[1] == 110 || sps[1] == 122 || sps[1] == 144) {
    // The High profiles' fields: 4:2:0 and 8-bit samples, which is what VideoRecorder encodes.
    b.u8(0xFC | 1), b.u8(0xF8 | 0), b.u8(0xF8 | 0), b.u8(0);
  }
  b.close(avcc);
  b.close(avc1);
  b.close(stsd);
  const size_t stts = b.open("stts");  // §8.6.1.2: every sample one frame long
  b.version_and_flags(0, 0);
  b.u32(samples ? 1 : 0);
  if (samples) b.u32(uint32_t(samples)), b.u32(sample_duration_);
  b.close(stts);
  const size_t stss = b.open("stss");  // §8.6.2: the key frames
  b.version_and_flags(0, 0);
  b.u32(uint32_t(key_samples_.size()));
  for (const uint32_t number : key_samples_) b.u32(number);
  b.close(stss);
  const size_t stsc = b.open("stsc");  // §8.7.4: all samples in one chunk
  b.version_and_flags(0, 0);
  b.u32(samples ? 1 : 0);
  if (samples) b.u32(1), b.u32(uint32_t(samples)), b.u32(1);
  b.close(stsc);
  const size_t stsz = b.open("stsz");  // §8.7.3
  b.version_and_flags(0, 0);
  b.u32(0), b.u32(uint32_t(samples));
  for (const uint32_t size : sample_sizes_) b.u32(size);
  b.close(stsz);
  const size_t stco = b.open("stco");  // §8.7.5: the chunk starts where the media data does
  b.version_and_flags(0, 0);
  b.u32(samples ? 1 : 0);
  if (samples) b.u32(uint32_t(media_start_ + kMediaHeaderBytes));
  b.close(stco);
  b.close(stbl);
  b.close(minf);
  b.close(mdia);
  b.close(trak);
  b.close(moov);
  return b.bytes();
}

void Mp4File::finish() {
  if (!file_) return;
  write(movie_box());
  // The media data's 64-bit size, now known.
  Boxes size;
  size.u64(kMediaHeaderBytes + media_bytes_);
  errno = 0;
  if (std::fseek(file_, long(media_start_ + 8), SEEK_SET) != 0) fail("seeking failed");
  write(size.bytes());
  std::FILE* file = file_;
  file_ = nullptr;
  errno = 0;
  if (std::fclose(file) != 0) fail("closing the file failed");
}

}  // namespace clothloop::render_detail
