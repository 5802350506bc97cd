#include "core/png_writer.h"

#include <libdeflate.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string_view>

namespace simip {
namespace {

void PutU32(std::vector<uchar>& out, uint32_t v) {
  out.push_back(static_cast<uchar>(v >> 24));
  out.push_back(static_cast<uchar>(v >> 16));
  out.push_back(static_cast<uchar>(v >> 8));
  out.push_back(static_cast<uchar>(v));
}

/// A chunk: length, type, data, CRC-32 of type and data.
void PutChunk(std::vector<uchar>& out, std::string_view type, const uchar* data, size_t n) {
  PutU32(out, static_cast<uint32_t>(n));
  const size_t start = out.size();
  out.insert(out.end(), type.begin(), type.end());
  out.insert(out.end(), data, data + n);
  PutU32(out, libdeflate_crc32(0, out.data() + start, out.size() - start));
}

/// One row in PNG order (RGB/RGBA, big-endian samples) at `dst`, from OpenCV's row of C
/// channels of T.
template <typename T, int C>
void PngRow(const T* src, int width, uchar* dst) {
  for (int x = 0; x < width; ++x, src += C, dst += C * sizeof(T)) {
    for (int c = 0; c < C; ++c) {
      // OpenCV's BGR(A) → RGB(A): the first and third channel swap.
      const T v = src[(C >= 3 && c < 3) ? 2 - c : c];
      if constexpr (sizeof(T) == 1) {
        dst[c] = v;
      } else {
        dst[2 * c] = static_cast<uchar>(v >> 8);
        dst[2 * c + 1] = static_cast<uchar>(v);
      }
    }
  }
}

/// The image's rows filtered into `filtered`: each a filter byte (2, up) and the row with each
/// byte minus the byte above it (the first row as it is: the row above is taken as zeros).
template <typename T, int C>
void UpFilter(const cv::Mat& image, std::vector<uchar>& filtered) {
  constexpr size_t kBpp = C * sizeof(T);
  const size_t row_bytes = static_cast<size_t>(image.cols) * kBpp;
  filtered.resize((row_bytes + 1) * image.rows);
  thread_local std::vector<uchar> rows[2];
  for (std::vector<uchar>& r : rows) r.resize(row_bytes);
  const uchar* above = nullptr;
  for (int y = 0; y < image.rows; ++y) {
    const uchar* in = image.ptr<uchar>(y);
    if constexpr (C != 1 || sizeof(T) != 1) {
      // Grey 8-bit rows are already in PNG order.
      std::vector<uchar>& row = rows[y % 2];
      PngRow<T, C>(image.ptr<T>(y), image.cols, row.data());
      in = row.data();
    }
    uchar* out = filtered.data() + y * (row_bytes + 1);
    out[0] = 2;
    if (!above) {
      std::memcpy(out + 1, in, row_bytes);
    } else {
      for (size_t i = 0; i < row_bytes; ++i) out[1 + i] = static_cast<uchar>(in[i] - above[i]);
    }
    above = in;
  }
}

template <typename T>
void UpFilter(const cv::Mat& image, std::vector<uchar>& filtered) {
  switch (image.channels()) {
    case 1:
      return UpFilter<T, 1>(image, filtered);
    case 3:
      return UpFilter<T, 3>(image, filtered);
    default:
      return UpFilter<T, 4>(image, filtered);
  }
}

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

/// libdeflate's compressor at `level` 1 or 2, one per thread (a compressor is not shared).
libdeflate_compressor* Compressor(int level) {
  thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> c[2] = {
      std::unique_ptr<libdeflate_compressor, CompressorDeleter>(libdeflate_alloc_compressor(1)),
      std::unique_ptr<libdeflate_compressor, CompressorDeleter>(libdeflate_alloc_compressor(2))};
  return c[level - 1].get();
}

/// Level 1 (a hash table of matches) is the fastest on textured images (1.4-1.6x level 2 on
/// the dataset look's) but slow on long runs of one byte, where level 2 (hash chains) is twice
/// as fast: the filtered rows of a flat image or a label image are more than 95% zeros, a
/// textured image's 25-75%.
int LevelFor(const std::vector<uchar>& filtered) {
  size_t zeros = 0;
  for (uchar b : filtered) zeros += b == 0;
  return 10 * zeros > 9 * filtered.size() ? 2 : 1;
}

}  // namespace

bool EncodePngFast(const cv::Mat& image, std::vector<uchar>& bytes) {
  const int depth = image.depth(), channels = image.channels();
  if (image.empty() || (depth != CV_8U && depth != CV_16U) || channels == 2 || channels > 4) {
    return false;
  }
  const int bytes_per_sample = depth == CV_8U ? 1 : 2;
  // The buffers stay with the thread: no page faults for a fresh few megabytes per image.
  thread_local std::vector<uchar> filtered, z;
  if (depth == CV_8U) {
    UpFilter<uint8_t>(image, filtered);
  } else {
    UpFilter<uint16_t>(image, filtered);
  }
  libdeflate_compressor* c = Compressor(LevelFor(filtered));
  if (!c) return false;
  z.resize(libdeflate_zlib_compress_bound(c, filtered.size()));
  const size_t zn =
      libdeflate_zlib_compress(c, filtered.data(), filtered.size(), z.data(), z.size());
  if (zn == 0) return false;

  static constexpr std::array<uchar, 8> kSignature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  // Colour types: 0 grey, 2 RGB, 6 RGBA.
  const uchar colour = channels == 1 ? 0 : channels == 3 ? 2 : 6;
  std::array<uchar, 13> ihdr{};
  const auto w = static_cast<uint32_t>(image.cols), h = static_cast<uint32_t>(image.rows);
  for (int i = 0; i < 4; ++i) {
    ihdr[i] = static_cast<uchar>(w >> (24 - 8 * i));
    ihdr[4 + i] = static_cast<uchar>(h >> (24 - 8 * i));
  }
  ihdr[8] = static_cast<uchar>(8 * bytes_per_sample);
  ihdr[9] = colour;  // compression, filter method, interlace: 0
  std::vector<uchar> out;
  out.reserve(zn + 64);
  out.insert(out.end(), kSignature.begin(), kSignature.end());
  PutChunk(out, "IHDR", ihdr.data(), ihdr.size());
  PutChunk(out, "IDAT", z.data(), zn);
  PutChunk(out, "IEND", nullptr, 0);
  bytes = std::move(out);
  return true;
}

}  // namespace simip
