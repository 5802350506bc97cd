#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/view.h"

namespace simip::planner::learned {

/// Sets the threads torch uses for intra-op work (inference and training).
void SetTorchThreads(int threads);

/// One detected object in full-image pixels.
struct Detection {
  ObjectClass cls = ObjectClass::kNone;
  cv::Rect2f bbox;  ///< x, y, w, h
  float score = 0;
  float vertical_prob = 0;  ///< P(standing vertical)
  bool vertical() const { return vertical_prob > 0.5f; }
};

/// CenterNet-style detector (heatmap per class, class-specific size and offset, pose logit) on a
/// small encoder–decoder at 256×192, output stride 4. Weights from `simip train detector`.
/// Torch stays in the .cc (pimpl).
class Detector {
 public:
  /// Throws InputError (`<path>: …`) for a missing, empty, truncated or mismatched file.
  explicit Detector(const std::string& weights_path);
  ~Detector();
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  /// Detections of a BGR image of any size, best first: per-class local maxima (3×3) of the
  /// heatmap with score ≥ `min_score`, at most `max_dets`.
  std::vector<Detection> Detect(const cv::Mat& bgr, float min_score = 0.05f,
                                int max_dets = 100) const;
  /// The classes the weights know, in the order of their heatmaps (the class list `simip
  /// train` wrote into them; the seven built-in classes for files from before).
  const std::vector<ObjectClass>& classes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Per-crop output of the segmenter, at the crop's full-image size.
struct CropMasks {
  cv::Rect crop;             ///< full-image box the crop covers (may extend past the image)
  cv::Mat object;            ///< CV_32FC1 P(object), crop-sized
  std::vector<cv::Mat> aff;  ///< 4 × CV_32FC1: grasp, place-on, obstruct, hole
};

/// The crop a segmenter reads around a detection box: the box grown by 15% + 4 px per side.
cv::Rect CropAround(const cv::Rect2f& bbox);

/// U-Net on bbox crops (96×96, class given as 7 one-hot input planes) with two heads:
/// object/background and 4 affordance channels (multi-label). The box segmenter is the same
/// network trained on box crops only, at 192×192 (`simip train box-segmenter`).
/// The most detections one forward pass of a segmenter takes (Segment cuts larger frames).
constexpr size_t kSegmentChunk = 16;

class Segmenter {
 public:
  /// Throws InputError (`<path>: …`) for a missing, empty, truncated or mismatched file (a
  /// box segmenter's file where an object segmenter's is expected, or the reverse).
  explicit Segmenter(const std::string& weights_path, bool box = false);
  ~Segmenter();
  Segmenter(const Segmenter&) = delete;
  Segmenter& operator=(const Segmenter&) = delete;

  /// One CropMasks per box (crop = CropAround(box)), run as one batch; the logits are the mean
  /// over the crop and its flips (horizontal, vertical and double; the box segmenter horizontal
  /// only).
  std::vector<CropMasks> Segment(const cv::Mat& bgr, const std::vector<Detection>& dets) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simip::planner::learned
