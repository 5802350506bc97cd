#pragma once

#include <map>
#include <vector>

namespace simip::planner::learned {

/// A box of the COCO detection format ([x, y, w, h] px); `score` is ignored for ground truth.
struct CocoBox {
  int image_id = 0;
  int category_id = 0;
  double x = 0, y = 0, w = 0, h = 0;
  double score = 1;
};

struct CocoEval {
  double map = 0;   ///< AP@[.50:.05:.95], mean over categories with ground truth
  double ap50 = 0;  ///< AP at IoU .50
  double ap75 = 0;
  std::map<int, double> ap_per_category;    ///< category → AP@[.50:.95]
  std::map<int, double> ap50_per_category;  ///< category → AP@.50
  int categories = 0;  ///< categories with ground truth (the mean is over these)
};

/// COCO box IoU (areas w·h, no +1).
double BoxIou(const CocoBox& a, const CocoBox& b);

/// COCO detection AP as pycocotools computes it (iouType "bbox", area "all", no crowds): per
/// image and category the detections, best score first and at most `max_dets`, are matched
/// greedily to the unmatched ground truth of highest IoU ≥ t for t = .50, .55, …, .95;
/// precision is made monotone and read at 101 recall points (0, .01, …, 1), unreached ones 0;
/// AP is the mean over the 101 points, then over thresholds, then over categories that have
/// ground truth (a category without detections scores 0; one without ground truth is left out).
CocoEval EvaluateDetections(const std::vector<CocoBox>& ground_truth,
                            const std::vector<CocoBox>& detections, int max_dets = 100);

}  // namespace simip::planner::learned
