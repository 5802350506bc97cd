// libsimip_codecs.so: OpenCV's imgcodecs behind the table of image_codecs.h. Linked to OpenCV
// alone, so any program of simip can load it.
#include <opencv2/imgcodecs.hpp>

#include "core/image_codecs.h"

namespace {

cv::Mat Read(const std::string& path, int flags) { return cv::imread(path, flags); }

cv::Mat Decode(const std::vector<uchar>& bytes, int flags) { return cv::imdecode(bytes, flags); }

bool Encode(const std::string& ext, const cv::Mat& image, std::vector<uchar>& bytes,
            const std::vector<int>& params) {
  return cv::imencode(ext, image, bytes, params);
}

constexpr simip::CodecsPlugin kTable{Read, Decode, Encode};

}  // namespace

extern "C" const simip::CodecsPlugin* simip_codecs_plugin() { return &kTable; }
