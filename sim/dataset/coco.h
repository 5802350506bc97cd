#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/io.h"

namespace simip::sim {

/// A binary mask as COCO run-length encoding: `counts` are alternating runs of 0s and 1s
/// (starting with 0s, possibly an empty run) over the pixels in column-major order, the way
/// pycocotools stores masks.
struct Rle {
  int height = 0;
  int width = 0;
  std::vector<uint32_t> counts;

  int64_t Area() const;
  /// [x, y, w, h] of the set pixels (pycocotools toBbox); zeros for an empty mask.
  std::array<int, 4> Bbox() const;
  /// pycocotools' compressed `counts` string (LEB128-like, 5 bits a char, deltas from i-2).
  std::string ToString() const;
  /// {"size": [h, w], "counts": "<string>"}.
  Json ToJson() const;
  /// CV_8UC1, 1 where set.
  cv::Mat Decode() const;

  static Rle FromString(const std::string& counts, int height, int width);
  /// Every non-zero pixel of a CV_8UC1 mask is set.
  static Rle FromMask(const cv::Mat& mask);
};

/// Accumulates runs of 1s given as [start, start + length) in column-major pixel order, in
/// increasing order; adjacent runs merge.
class RleBuilder {
 public:
  void Add(uint64_t start, uint64_t length);
  Rle Finish(int height, int width) const;
  bool empty() const { return counts_.empty(); }

 private:
  std::vector<uint32_t> counts_;
  uint64_t end_ = 0;
};

/// RLEs of every object of a label image in one pass: `labels` is CV_16UC1 (instance ids)
/// or CV_32SC1; a key is the pixel value. Zero is background and gets no entry.
std::map<uint32_t, Rle> RlesByValue(const cv::Mat& labels);

/// Per object id and affordance bit (1, 2, 4, 8): the pixels of that object whose affordance
/// mask has the bit. `instance` CV_16UC1, `affordance` CV_8UC1.
std::map<std::pair<int, int>, Rle> AffordanceRles(const cv::Mat& instance,
                                                  const cv::Mat& affordance);

/// The COCO categories (id = ObjectClass value): the seven built-in classes, or `classes`, the
/// names of ids 1…n, when a dataset's assets name classes of their own.
Json CocoCategories(const std::vector<std::string>& classes = {});

}  // namespace simip::sim
