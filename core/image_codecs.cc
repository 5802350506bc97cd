#include "core/image_codecs.h"

#include <opencv2/imgcodecs.hpp>

#include "core/plugin.h"
#include "core/png_writer.h"

namespace simip {
namespace {

const CodecsPlugin& Codecs() {
  using Entry = const CodecsPlugin* (*)();
  static const CodecsPlugin* table =
      reinterpret_cast<Entry>(PluginSymbol("libsimip_codecs.so", "simip_codecs_plugin"))();
  return *table;
}

}  // namespace

std::vector<int> PngParams(int level) {
  if (level == kFastPng) return {};
  return {cv::IMWRITE_PNG_COMPRESSION, level};
}

cv::Mat ReadImageFile(const std::string& path, int flags) { return Codecs().read(path, flags); }

cv::Mat DecodeImage(const std::vector<uchar>& bytes, int flags) {
  return Codecs().decode(bytes, flags);
}

bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<uchar>& bytes,
                 const std::vector<int>& params) {
  // The fast path is simip's own encoder: no plugin to load for it.
  if (ext == ".png" && params.empty() && EncodePngFast(image, bytes)) return true;
  return Codecs().encode(ext, image, bytes, params);
}

}  // namespace simip
