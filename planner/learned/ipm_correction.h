#pragma once
// The learned correction of inverse-perspective top views (torch-free header; the network and
// its training live in ipm_correction.cc).

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "planner/learned/dataset.h"
#include "planner/learned/train.h"

namespace simip::planner::learned {

/// The correction works at 512×384 (the scale-0.5 rig it was trained on): everything above the
/// table smears over a fixed number of pixels at a fixed resolution, so inputs of another size
/// are resized to it and the output back.
constexpr int kIpmW = 512, kIpmH = 384;

/// The default rig (core/camera.h) is its own mirror image: side cameras at azimuths 45°, 135°,
/// 225°, 315° and the top camera's principal point at the image centre. So the top view flipped
/// left–right (`flip` 0), up–down (1) or both (2; the order of nets.h's kAllFlips) is what the
/// rig sees of the mirrored scene, side camera `camera` then standing where this one names:
/// 0↔1 and 2↔3 left–right, 0↔3 and 1↔2 up–down, 0↔2 and 1↔3 both.
int MirroredSideCamera(int flip, int camera);

/// U-Net from the four side views warped onto the table plane (each alone, black where unseen)
/// and their blend to the true top view: the paper's §VI correction. The network predicts a
/// residual over the blend.
class IpmCorrector {
 public:
  /// Throws InputError naming the file for missing, bad or mismatched weights.
  explicit IpmCorrector(const std::string& weights, int threads = 1);
  ~IpmCorrector();
  IpmCorrector(const IpmCorrector&) = delete;
  IpmCorrector& operator=(const IpmCorrector&) = delete;
  /// `warped`: four CV_8UC3 views (sim::IpmMapper::Warp), `blend` the IPM top view
  /// (sim::IpmMapper::Map), all one size; returns the corrected top view at that size: the mean
  /// of the network's outputs on the input and on its three mirror images (MirroredSideCamera),
  /// each flipped back, as the segmenters average over flips.
  cv::Mat Correct(const std::vector<cv::Mat>& warped, const cv::Mat& blend) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The valid views of a dataset image (ViewImage, `simip train|eval --view`).
inline constexpr const char* kDatasetViews = "top | ipm | ipm-corrected";

/// What a dataset image shows under `view`: its top render (`top`), the IPM top view of its
/// side cameras (`ipm`, the `ipm_rgb_file`), or that view corrected by `corrector`
/// (`ipm-corrected`; null is refused), BGR at the size of the image's label images. Throws
/// InputError for an unknown view or a dataset without IPM views.
cv::Mat ViewImage(const DatasetImage& image, const std::string& view,
                  const IpmCorrector* corrector);

/// `simip train ipm`: L1 on random 256×192 crops of the 512×384 pairs of `simip generate
/// --cameras all --scale 0.5` output (the images' `ipm_side_files` and `ipm_rgb_file` against
/// the true top view), with the checkpoint/resume contract of Train().
TrainResult TrainIpmCorrection(const TrainOptions& options);

}  // namespace simip::planner::learned
