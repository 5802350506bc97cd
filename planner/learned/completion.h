#pragma once
// Learned object completion (de-occlusion), the paper's §IV after PCNet (Zhan et al. 2020):
// PCNet-M completes an object's mask from its visible mask and its occluders', PCNet-C its
// BGR with partial convolutions, trained against an SN-PatchGAN. Torch-free header; networks
// in completion_nets.{h,cc}, training in completion_train.cc.

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "planner/learned/train.h"
#include "planner/perception.h"

namespace simip::planner::learned {

class Segmenter;

/// Side of the square object crop PCNet-M reads, and PCNet-C when its weights record no other
/// (`simip train completion-content --crop`; the paper's is 256).
constexpr int kCompSize = 64;

/// The square region both networks read around an object box: 1.5 × its longer side + 8 px,
/// centred on the box (may extend past the image; pixels there are black).
cv::Rect CompletionCrop(const cv::Rect& box);

/// PCNet-M + PCNet-C from `<dir>/completion_mask.pt` and `<dir>/completion_content.pt`, and the
/// object segmenter `<dir>/segmenter.pt` run again on each completed object for its affordances.
class LearnedCompleter : public Completer {
 public:
  /// Throws InputError naming the file for missing, bad or mismatched weights.
  explicit LearnedCompleter(const std::string& dir);
  ~LearnedCompleter() override;
  LearnedCompleter(const LearnedCompleter&) = delete;
  LearnedCompleter& operator=(const LearnedCompleter&) = delete;

  /// PCNet's order recovery and completion: for every pair of touching objects, A's mask
  /// completed with B as the occluder and B's with A; the one that grows more into the other
  /// is below. Each object under others is then completed with all of them as occluders; its
  /// amodal mask is its visible mask and what the network adds on its occluders.
  std::map<int, cv::Mat> Amodal(const cv::Mat& bgr, const cv::Mat& instance,
                                int skip) const override;
  void Fill(const cv::Mat& bgr, cv::Rect box, ObjectClass cls, const cv::Mat& visible,
            const cv::Mat& hidden, Appearance& a) const override;

  /// PCNet-M alone: the whole-object mask (image-sized, 255 = object) of `modal` given the
  /// `occluder` pixels (both image-sized CV_8UC1).
  cv::Mat CompleteMask(const cv::Mat& bgr, const cv::Mat& modal, const cv::Mat& occluder) const;
  /// The side of the square crop PCNet-C reads (its weights' ReadWeightsCrop).
  int content_crop() const;
  /// PCNet-C alone: `bgr` with the `hole` pixels (image-sized CV_8UC1) of the object whose
  /// visible pixels are `visible` filled in.
  cv::Mat CompleteContent(const cv::Mat& bgr, const cv::Mat& visible, const cv::Mat& hole) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `simip train completion-mask` (PCNet-M) and `completion-content` (PCNet-C with the
/// SN-PatchGAN), self-supervised as PCNet: a visible object is partly erased by another
/// object's mask placed over it (or, for a quarter of the mask samples, under it, where
/// nothing must grow) and the network restores it. Never reads amodal labels. Checkpoint and
/// resume as Train().
TrainResult TrainCompletion(const TrainOptions& options);

}  // namespace simip::planner::learned
