// COCO detection AP on hand-made detection lists with answers worked out by hand (pycocotools'
// definition: 10 IoU thresholds, 101 recall points, maxDets 100).
#include "planner/learned/coco_eval.h"

#include <gtest/gtest.h>

namespace simip::planner::learned {
namespace {

CocoBox Box(int image, int cat, double x, double y, double w, double h, double score = 1) {
  CocoBox b;
  b.image_id = image;
  b.category_id = cat;
  b.x = x;
  b.y = y;
  b.w = w;
  b.h = h;
  b.score = score;
  return b;
}

std::vector<CocoBox> TwoImages() {
  return {Box(1, 1, 10, 10, 50, 40), Box(1, 2, 100, 100, 30, 30), Box(2, 1, 200, 50, 60, 60),
          Box(2, 7, 0, 0, 400, 300)};
}

TEST(CocoEval, PerfectDetectionsScoreOne) {
  std::vector<CocoBox> dets = TwoImages();
  for (size_t i = 0; i < dets.size(); ++i) dets[i].score = 0.9 - 0.1 * static_cast<double>(i);
  const CocoEval r = EvaluateDetections(TwoImages(), dets);
  EXPECT_DOUBLE_EQ(r.map, 1.0);
  EXPECT_DOUBLE_EQ(r.ap50, 1.0);
  EXPECT_EQ(r.categories, 3);
  for (const auto& [c, ap] : r.ap_per_category) EXPECT_DOUBLE_EQ(ap, 1.0) << c;
}

TEST(CocoEval, OneMissedObjectHalvesRecall) {
  // Two cups, one found: precision 1 up to recall 0.5, so 51 of the 101 points are 1.
  const std::vector<CocoBox> gt = {Box(1, 2, 0, 0, 20, 20), Box(1, 2, 100, 0, 20, 20)};
  const std::vector<CocoBox> dt = {Box(1, 2, 0, 0, 20, 20, 0.8)};
  const CocoEval r = EvaluateDetections(gt, dt);
  EXPECT_NEAR(r.map, 51.0 / 101.0, 1e-12);
  EXPECT_NEAR(r.ap50, 51.0 / 101.0, 1e-12);
}

TEST(CocoEval, DuplicateBelowTheTrueDetectionCostsNothing) {
  // TP at 0.9 then a duplicate (FP) at 0.8: recall reaches 1 at precision 1 first.
  const std::vector<CocoBox> gt = {Box(1, 1, 0, 0, 20, 20)};
  const std::vector<CocoBox> dt = {Box(1, 1, 0, 0, 20, 20, 0.9), Box(1, 1, 1, 1, 20, 20, 0.8)};
  EXPECT_DOUBLE_EQ(EvaluateDetections(gt, dt).map, 1.0);
}

TEST(CocoEval, DuplicateAboveAnotherTrueDetectionLowersPrecision) {
  // Two objects; order TP(0.9), duplicate FP(0.8), TP(0.7): recall 0.5 at precision 1, recall 1
  // at precision 2/3 → 51 points at 1 and 50 at 2/3.
  const std::vector<CocoBox> gt = {Box(1, 1, 0, 0, 20, 20), Box(1, 1, 100, 0, 20, 20)};
  const std::vector<CocoBox> dt = {Box(1, 1, 0, 0, 20, 20, 0.9), Box(1, 1, 0, 0, 20, 20, 0.8),
                                   Box(1, 1, 100, 0, 20, 20, 0.7)};
  EXPECT_NEAR(EvaluateDetections(gt, dt).map, (51.0 + 50.0 * 2.0 / 3.0) / 101.0, 1e-12);
}

TEST(CocoEval, WrongClassIsAMissAndAFalsePositive) {
  // A can and a cup; the cup is reported as a can (lower score). Can: TP then FP → AP 1. Cup: no
  // detection → AP 0. Mean over the two categories with ground truth: 0.5.
  const std::vector<CocoBox> gt = {Box(1, 1, 0, 0, 30, 30), Box(1, 2, 100, 0, 20, 20)};
  const std::vector<CocoBox> dt = {Box(1, 1, 0, 0, 30, 30, 0.9), Box(1, 1, 100, 0, 20, 20, 0.6)};
  const CocoEval r = EvaluateDetections(gt, dt);
  EXPECT_DOUBLE_EQ(r.ap_per_category.at(1), 1.0);
  EXPECT_DOUBLE_EQ(r.ap_per_category.at(2), 0.0);
  EXPECT_DOUBLE_EQ(r.map, 0.5);
  // A class that has detections but no ground truth is left out of the mean.
  const std::vector<CocoBox> dt2 = {Box(1, 1, 0, 0, 30, 30, 0.9), Box(1, 2, 100, 0, 20, 20, 0.8),
                                    Box(1, 5, 300, 0, 20, 20, 0.7)};
  EXPECT_DOUBLE_EQ(EvaluateDetections(gt, dt2).map, 1.0);
  EXPECT_EQ(EvaluateDetections(gt, dt2).categories, 2);
}

TEST(CocoEval, LowIouBoxCountsOnlyAtLowThresholds) {
  // IoU 0.72: a match at .50 … .70 (5 thresholds), a miss at .75 … .95.
  const std::vector<CocoBox> gt = {Box(1, 6, 0, 0, 10, 10)};
  const std::vector<CocoBox> dt = {Box(1, 6, 0, 0, 10, 7.2, 0.9)};
  EXPECT_NEAR(BoxIou(gt[0], dt[0]), 0.72, 1e-12);
  const CocoEval r = EvaluateDetections(gt, dt);
  EXPECT_NEAR(r.map, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(r.ap50, 1.0);
  EXPECT_DOUBLE_EQ(r.ap75, 0.0);
}

TEST(CocoEval, MaxDetsKeepsTheBestScoredPerImage) {
  // Three false positives scored above the true one; with maxDets 3 the true one is dropped.
  const std::vector<CocoBox> gt = {Box(1, 3, 0, 0, 40, 40)};
  std::vector<CocoBox> dt = {Box(1, 3, 0, 0, 40, 40, 0.5)};
  for (int i = 0; i < 3; ++i) dt.push_back(Box(1, 3, 100.0 + 50 * i, 100, 40, 40, 0.9));
  EXPECT_DOUBLE_EQ(EvaluateDetections(gt, dt, 3).map, 0.0);
  EXPECT_NEAR(EvaluateDetections(gt, dt, 100).map, 0.25, 1e-12);  // precision 1/4 at recall 1
}

TEST(CocoEval, NoDetectionsScoreZero) {
  EXPECT_DOUBLE_EQ(EvaluateDetections(TwoImages(), {}).map, 0.0);
  EXPECT_EQ(EvaluateDetections({}, {}).categories, 0);
}

}  // namespace
}  // namespace simip::planner::learned
