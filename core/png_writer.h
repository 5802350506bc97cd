#pragma once

// simip's own PNG encoder for the fast path (core/image_codecs.h, kFastPng): the sub filter on
// every row, like OpenCV's fast path, and the rows compressed in one piece by libdeflate at
// level 1 or 2 (by the image: png_writer.cc) — a plain zlib stream, so every PNG reader reads
// it, with the same pixels as cv::imencode; faster than OpenCV's fast path by 1.4-2x and smaller
// (bench/dataset_bench --benchmark_filter=Encode).

#include <opencv2/core.hpp>
#include <vector>

namespace simip {

/// A PNG of `image`: 8 or 16 bits, 1, 3 or 4 channels (3 and 4 are OpenCV's BGR and BGRA, written
/// as RGB and RGBA). False, and `bytes` untouched, for any other type or an empty image.
bool EncodePngFast(const cv::Mat& image, std::vector<uchar>& bytes);

}  // namespace simip
