#pragma once

// simip's own PNG encoder for the fast path (core/image_codecs.h, kFastPng): the up filter on
// every row and the rows compressed in one piece by libdeflate at level 1 or 2 (by the image:
// png_writer.cc) — a plain zlib stream that every PNG reader reads, with the same pixels as
// cv::imencode. Against OpenCV's fast path (the sub filter, zlib level 1, run-length matching;
// bench/dataset_bench --benchmark_filter=Encode): a textured render in half the time and 0.8 of
// the bytes, a flat render and a label image 1.1-1.2x faster.

#include <opencv2/core.hpp>
#include <vector>

namespace simip {

/// A PNG of `image`: 8 or 16 bits, 1, 3 or 4 channels (3 and 4 are OpenCV's BGR and BGRA, written
/// as RGB and RGBA). False, and `bytes` untouched, for any other type or an empty image.
bool EncodePngFast(const cv::Mat& image, std::vector<uchar>& bytes);

}  // namespace simip
