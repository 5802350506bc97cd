#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "planner/learned/detector.h"
#include "planner/perception.h"

namespace simip::planner::learned {

/// What the networks make of one image.
struct LearnedOutput {
  /// Every detection scored ≥ the requested minimum, best first; bbox refined to the tight box
  /// of its mask when the mask is not empty.
  std::vector<Detection> detections;
  std::vector<cv::Rect> mask_rects;  ///< per detection: where `masks` sits in the image
  std::vector<cv::Mat> masks;        ///< per detection: CV_8UC1 (255 = object), rect-sized
  /// Indices of the detections that became instances (instance id = position + 1).
  std::vector<int> kept;
  /// Per kept detection: the class it is reported as, its detection's class or kUnknown for an
  /// object of a class the weights do not know (LearnedModels::Run).
  std::vector<ObjectClass> kept_cls;
  cv::Mat instance;    ///< CV_16UC1
  cv::Mat class_id;    ///< CV_8UC1
  cv::Mat affordance;  ///< CV_8UC1 AffordanceBit
  cv::Mat part;        ///< CV_8UC1 compartments: components of the box's place-on pixels
  int box_instance = 0;
  int compartments = 0;
};

/// Detector and segmenter weights of a models folder (`detector.pt`, `segmenter.pt`,
/// `box_segmenter.pt`).
class LearnedModels {
 public:
  /// Throws InputError naming the file for missing or bad weights. Sets torch's intra-op
  /// threads to `threads`: one by default, which is fastest when the other core is busy (the
  /// bench runs one process per core; two threads on a loaded machine took 0.7–1.8 s instead
  /// of 0.12 s per scene).
  explicit LearnedModels(const std::string& dir, int threads = 1, bool unknown_objects = false);
  /// Runs both networks: detections ≥ `min_score` are segmented; those ≥ `keep_score` (after
  /// class-agnostic suppression of boxes overlapping a better one by IoU > 0.7, and one box
  /// only) are pasted into the label maps, pixel by pixel to the most confident mask.
  /// An object of a class the weights do not know: where no detection reaches `keep_score` and
  /// none that does overlaps (IoU > 0.3), but detections of two or more classes at one place
  /// (IoU > 0.5 with the best of them, each ≥ 0.05) sum to `keep_score`, the best of them is
  /// kept as an object of class kUnknown when `unknown_objects` (the constructor's): never
  /// given one of the known classes.
  LearnedOutput Run(const cv::Mat& bgr, float min_score = 0.3f, float keep_score = 0.3f) const;
  /// The classes the detector's weights know (Detector::classes).
  const std::vector<ObjectClass>& classes() const;

 private:
  std::shared_ptr<const Detector> detector_;
  std::shared_ptr<const Segmenter> segmenter_;
  std::shared_ptr<const Segmenter> box_segmenter_;
  bool unknown_objects_ = false;
};

/// The paper's perception: RGB only (channels() = 0), or RGB and depth (`learned-rgbd`). The
/// networks' label maps go through the same layer builder as the oracle's. Without depth the
/// pose comes from the detector's pose head and the 3-D shape from the pose dictionary's models
/// fitted to the masks (`learned`; DepthFromModels), or the layers are flat
/// (`learned-flat`: PerceptionOptions::perspective is ignored, the paper's way). Names: the
/// pose-dictionary asset of the class when it is the only one, or the one whose mean colour is
/// clearly nearest, else "<class>_<id>".
class LearnedPerception : public Perception {
 public:
  /// `model_depth` (RGB only, with a dictionary): give the layers 3-D models from the
  /// dictionary's models fitted to the masks (DepthFromModels); off: flat layers.
  LearnedPerception(std::shared_ptr<const LearnedModels> models, PerceptionOptions options,
                    bool use_depth = false, bool model_depth = true);
  ParsedScene Parse(const Observation& observation) const override;
  std::string name() const override { return name_; }
  /// Depth for `learned-rgbd`; the amodal labels for `--completion oracle`.
  unsigned channels() const override {
    return (use_depth_ ? kChannelDepth : 0u) | (oracle_amodal_ ? kChannelAmodal : 0u);
  }
  std::string completion() const override { return CompletionName(options_); }
  /// The label maps and identity Parse() would build on (for evaluation and tests).
  LabelMaps Labels(const cv::Mat& bgr, const cv::Mat& depth, LearnedOutput* out = nullptr) const;

 private:
  std::shared_ptr<const LearnedModels> models_;
  PerceptionOptions options_;
  bool use_depth_;
  bool model_depth_ = false;
  bool oracle_amodal_ = false;  ///< completion from the renderer's amodal masks
  std::string name_;            ///< learned | learned-rgbd | learned-flat (as asked for)
};

}  // namespace simip::planner::learned
