#include "image_codecs.h"

#include <png.h>
#include <tiffio.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "clothloop/core/errors.h"

namespace clothloop::image_codecs {
namespace {

// ---- PNG ----------------------------------------------------------------------------------
// libpng reports errors by longjmp to the last setjmp. The functions that call it hold only
// trivially destructible locals, so the jump skips no destructor.

struct PngSource {
  const std::string* bytes;
  size_t at = 0;
};

void png_read_from_memory(png_structp png, png_bytep out, png_size_t count) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (count > source->bytes->size() - source->at) png_error(png, "the file ends early");
  std::memcpy(out, source->bytes->data() + source->at, count);
  source->at += count;
}

void png_on_error(png_structp png, png_const_charp message) {
  *static_cast<std::string*>(png_get_error_ptr(png)) = message;
  png_longjmp(png, 1);
}

void png_on_warning(png_structp, png_const_charp) {}

struct PngHeader {
  png_uint_32 width = 0, height = 0;
  int channels = 0, bit_depth = 0;
};

bool read_png_header(png_structp png, png_infop info, PngHeader* header) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  png_set_expand(png);  // palette → BGR, grey below 8 bits → 8, tRNS → alpha
  if (png_get_bit_depth(png, info) == 16) png_set_swap(png);  // PNG is big-endian
  png_set_bgr(png);                                            // OpenCV's channel order
  png_read_update_info(png, info);
  header->width = png_get_image_width(png, info);
  header->height = png_get_image_height(png, info);
  header->channels = png_get_channels(png, info);
  header->bit_depth = png_get_bit_depth(png, info);
  return true;
}

bool read_png_rows(png_structp png, png_infop info, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_image(png, rows);
  png_read_end(png, info);
  return true;
}

bool write_png_rows(png_structp png, png_infop info, std::FILE* file, const cv::Mat& image, png_bytepp rows) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_init_io(png, file);
  const int colour = image.channels() == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY;
  const int bit_depth = image.depth() == CV_16U ? 16 : 8;
  png_set_IHDR(png, info, png_uint_32(image.cols), png_uint_32(image.rows), bit_depth, colour, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 1);  // fast, as OpenCV's default: episodes write a few a pull
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);
  if (colour == PNG_COLOR_TYPE_RGB) png_set_bgr(png);
  png_write_image(png, rows);
  png_write_end(png, info);
  return true;
}

// ---- TIFF ---------------------------------------------------------------------------------
// libtiff reports errors through a process-wide handler: the message goes to this thread's
// last error, read by the call that failed.

thread_local std::string tiff_error;

void tiff_on_error(const char*, const char* format, va_list args) {
  char message[512];
  std::vsnprintf(message, sizeof message, format, args);
  tiff_error = message;
}

void tiff_on_warning(const char*, const char*, va_list) {}

void install_tiff_handlers() {
  static const bool installed = [] {
    TIFFSetErrorHandler(tiff_on_error);
    TIFFSetWarningHandler(tiff_on_warning);
    return true;
  }();
  (void)installed;
}

struct TiffSource {
  const std::string* bytes;
  toff_t at = 0;
};

tmsize_t tiff_read(thandle_t handle, void* out, tmsize_t count) {
  auto* source = static_cast<TiffSource*>(handle);
  const toff_t size = source->bytes->size();
  const toff_t left = source->at < size ? size - source->at : 0;
  const toff_t taken = std::min<toff_t>(toff_t(std::max<tmsize_t>(count, 0)), left);
  std::memcpy(out, source->bytes->data() + source->at, size_t(taken));
  source->at += taken;
  return tmsize_t(taken);
}

tmsize_t tiff_write(thandle_t, void*, tmsize_t) { return 0; }

toff_t tiff_seek(thandle_t handle, toff_t offset, int whence) {
  auto* source = static_cast<TiffSource*>(handle);
  const toff_t size = source->bytes->size();
  if (whence == SEEK_CUR) offset += source->at;
  if (whence == SEEK_END) offset += size;
  source->at = offset;
  return offset;
}

int tiff_close(thandle_t) { return 0; }
toff_t tiff_size(thandle_t handle) { return static_cast<TiffSource*>(handle)->bytes->size(); }
int tiff_map(thandle_t, void**, toff_t*) { return 0; }
void tiff_unmap(thandle_t, void*, toff_t) {}

struct TiffFile {
  TIFF* tiff = nullptr;
  ~TiffFile() {
    if (tiff) TIFFClose(tiff);
  }
};

template <class T>
T tiff_field(TIFF* tiff, ttag_t tag, T fallback) {
  T value = fallback;
  return TIFFGetFieldDefaulted(tiff, tag, &value) == 1 ? value : fallback;
}

}  // namespace

cv::Mat decode_png(const std::string& bytes, const std::string& name) {
  std::string error;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, png_on_error, png_on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::runtime_error(name + ": cannot start a PNG decoder");
  }
  PngSource source{&bytes};
  png_set_read_fn(png, &source, png_read_from_memory);
  PngHeader header;
  cv::Mat image;
  std::vector<png_bytep> rows;
  bool ok = read_png_header(png, info, &header);
  if (ok) {
    image.create(int(header.height), int(header.width),
                 CV_MAKETYPE(header.bit_depth == 16 ? CV_16U : CV_8U, header.channels));
    rows.resize(size_t(image.rows));
    for (int r = 0; r < image.rows; ++r) rows[size_t(r)] = image.ptr(r);
    ok = read_png_rows(png, info, rows.data());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!ok) throw InputError(name + ": not a readable image (PNG: " + error + ")");
  return image;
}

cv::Mat decode_tiff(const std::string& bytes, const std::string& name) {
  install_tiff_handlers();
  tiff_error.clear();
  TiffSource source{&bytes};
  TiffFile file;
  file.tiff = TIFFClientOpen(name.c_str(), "rm", &source, tiff_read, tiff_write, tiff_seek, tiff_close, tiff_size,
                             tiff_map, tiff_unmap);
  const auto fail = [&](const std::string& why) {
    return InputError(name + ": not a readable image (TIFF: " + why + ")");
  };
  if (!file.tiff) throw fail(tiff_error.empty() ? "no image directory" : tiff_error);
  TIFF* tiff = file.tiff;
  const uint32_t width = tiff_field<uint32_t>(tiff, TIFFTAG_IMAGEWIDTH, 0);
  const uint32_t height = tiff_field<uint32_t>(tiff, TIFFTAG_IMAGELENGTH, 0);
  const uint16_t samples = tiff_field<uint16_t>(tiff, TIFFTAG_SAMPLESPERPIXEL, 1);
  const uint16_t bits = tiff_field<uint16_t>(tiff, TIFFTAG_BITSPERSAMPLE, 1);
  const uint16_t format = tiff_field<uint16_t>(tiff, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_UINT);
  const uint16_t planar = tiff_field<uint16_t>(tiff, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  int depth = -1;
  if (format == SAMPLEFORMAT_UINT && bits == 8) depth = CV_8U;
  if (format == SAMPLEFORMAT_UINT && bits == 16) depth = CV_16U;
  if (format == SAMPLEFORMAT_IEEEFP && bits == 32) depth = CV_32F;
  if (depth < 0) throw fail(std::to_string(bits) + "-bit samples of format " + std::to_string(format));
  if (samples < 1 || samples > 4) throw fail(std::to_string(samples) + " samples per pixel");
  if (TIFFIsTiled(tiff)) throw fail("tiled images are not read; write it in strips");
  if (samples > 1 && planar != PLANARCONFIG_CONTIG) throw fail("separate colour planes are not read");
  if (width < 1 || height < 1) throw fail("no pixels");
  cv::Mat image(int(height), int(width), CV_MAKETYPE(depth, samples));
  if (TIFFScanlineSize(tiff) != tmsize_t(image.cols * image.elemSize())) throw fail("unexpected row size");
  for (int r = 0; r < image.rows; ++r)
    if (TIFFReadScanline(tiff, image.ptr(r), uint32_t(r)) < 0)
      throw fail(tiff_error.empty() ? "row " + std::to_string(r) + " cannot be read" : tiff_error);
  return image;
}

bool write_png(const std::filesystem::path& path, const cv::Mat& image) {
  if (image.empty() || !(image.type() == CV_8UC1 || image.type() == CV_8UC3 || image.type() == CV_16UC1))
    throw std::invalid_argument("write_png: " + path.string() + ": only 8-bit grey or BGR and 16-bit grey");
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) return false;
  std::string error;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, png_on_error, png_on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  std::vector<png_bytep> rows(size_t(image.rows));
  for (int r = 0; r < image.rows; ++r) rows[size_t(r)] = const_cast<png_bytep>(image.ptr(r));
  bool ok = info && write_png_rows(png, info, file, image, rows.data());
  png_destroy_write_struct(&png, &info);
  ok = std::fclose(file) == 0 && ok;
  return ok;
}

bool write_tiff(const std::filesystem::path& path, const cv::Mat1f& image) {
  install_tiff_handlers();
  tiff_error.clear();
  if (image.empty()) throw std::invalid_argument("write_tiff: " + path.string() + ": empty image");
  TiffFile file;
  file.tiff = TIFFOpen(path.c_str(), "w");
  if (!file.tiff) return false;
  TIFF* tiff = file.tiff;
  bool ok = TIFFSetField(tiff, TIFFTAG_IMAGEWIDTH, uint32_t(image.cols)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_IMAGELENGTH, uint32_t(image.rows)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_SAMPLESPERPIXEL, uint16_t(1)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_BITSPERSAMPLE, uint16_t(32)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_SAMPLEFORMAT, uint16_t(SAMPLEFORMAT_IEEEFP)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_PLANARCONFIG, uint16_t(PLANARCONFIG_CONTIG)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_PHOTOMETRIC, uint16_t(PHOTOMETRIC_MINISBLACK)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_COMPRESSION, uint16_t(COMPRESSION_NONE)) == 1 &&
            TIFFSetField(tiff, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tiff, 0)) == 1;
  for (int r = 0; ok && r < image.rows; ++r)
    ok = TIFFWriteScanline(tiff, const_cast<float*>(image[r]), uint32_t(r), 0) == 1;
  TIFF* done = file.tiff;
  file.tiff = nullptr;
  TIFFClose(done);  // flushes; libtiff reports a failed flush through the error handler only
  return ok && tiff_error.empty();
}

}  // namespace clothloop::image_codecs
