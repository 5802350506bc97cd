#pragma once

// Image files and buffers (PNG, JPEG and whatever else OpenCV reads) through OpenCV's imgcodecs,
// loaded from the plugin libsimip_codecs.so the first time an image is read or written
// (core/plugin.h): the same encoder and decoder as cv::imread/imencode, byte for byte. The flags
// and parameters are OpenCV's (cv::IMREAD_*, cv::IMWRITE_*, from opencv2/imgcodecs.hpp).

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace simip {

/// cv::imread: an empty Mat when the file cannot be read or decoded.
cv::Mat ReadImageFile(const std::string& path, int flags);
/// cv::imdecode: an empty Mat when `bytes` is no image.
cv::Mat DecodeImage(const std::vector<uchar>& bytes, int flags);
/// cv::imencode with `ext` (".png", ".jpg"); false when OpenCV cannot encode it. A PNG without
/// parameters is written by EncodePngFast (core/png_writer.h), not OpenCV.
bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<uchar>& bytes,
                 const std::vector<int>& params = {});

/// The parameters of a PNG at zlib `level` 0-9, libpng choosing a filter per row; level
/// kFastPng (no parameters): simip's own encoder (core/png_writer.h) — the up filter on every
/// row, libdeflate at level 1 or 2 — for 8- and 16-bit images of 1, 3 or 4 channels, several times
/// faster than level 1 with libpng's choice (bench/dataset_bench --benchmark_filter=Encode),
/// the same pixels.
constexpr int kFastPng = -1;
std::vector<int> PngParams(int level);

/// The plugin's table (image_codecs_plugin.cc).
struct CodecsPlugin {
  cv::Mat (*read)(const std::string& path, int flags);
  cv::Mat (*decode)(const std::vector<uchar>& bytes, int flags);
  bool (*encode)(const std::string& ext, const cv::Mat& image, std::vector<uchar>& bytes,
                 const std::vector<int>& params);
};

}  // namespace simip

extern "C" {
const simip::CodecsPlugin* simip_codecs_plugin();
}
