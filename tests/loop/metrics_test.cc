#include "loop/metrics.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "loop/bench.h"

namespace simip::loop {
namespace {

TEST(Metrics, WilsonIntervalMatchesHandComputedValues) {
  // 9 of 10: centre (0.9 + 1.92/20) / 1.384 = 0.7197, half 0.2236 → [0.5958, 0.9821].
  const auto [lo, hi] = WilsonInterval(9, 10);
  EXPECT_NEAR(lo, 0.5958, 5e-4);
  EXPECT_NEAR(hi, 0.9821, 5e-4);
  const auto [lo0, hi0] = WilsonInterval(0, 20);
  EXPECT_DOUBLE_EQ(lo0, 0.0);
  EXPECT_NEAR(hi0, 0.1611, 5e-4);
  const auto [lo1, hi1] = WilsonInterval(20, 20);
  EXPECT_NEAR(lo1, 0.8389, 5e-4);
  EXPECT_DOUBLE_EQ(hi1, 1.0);
  const auto [lon, hin] = WilsonInterval(0, 0);
  EXPECT_DOUBLE_EQ(lon, 0.0);
  EXPECT_DOUBLE_EQ(hin, 1.0);
}

// SSIM of two flat images is the luminance term alone: (2·100·110 + C1) / (100² + 110² + C1)
// with C1 = (0.01·255)² = 6.5025 → 0.995476; equal images 1; noise far less; a mask selects.
TEST(Metrics, SsimMatchesHandComputedValues) {
  const cv::Mat a(64, 80, CV_8UC3, cv::Scalar::all(100)), b(64, 80, CV_8UC3, cv::Scalar::all(110));
  EXPECT_NEAR(Ssim(a, b), 22006.5025 / 22106.5025, 1e-4);
  cv::Mat noise(64, 80, CV_8UC3);
  cv::randu(noise, 0, 256);
  EXPECT_NEAR(Ssim(noise, noise), 1.0, 1e-6);
  cv::Mat other(64, 80, CV_8UC3);
  cv::randu(other, 0, 256);
  EXPECT_LT(Ssim(noise, other), 0.1);
  // Equal on the left half, 10 levels apart on the right; the left quarter is 1.
  cv::Mat c = a.clone();
  c.colRange(40, 80).setTo(cv::Scalar::all(110));
  cv::Mat left = cv::Mat::zeros(64, 80, CV_8UC1);
  left.colRange(0, 20).setTo(255);
  EXPECT_NEAR(Ssim(a, c, left), 1.0, 1e-6);
  EXPECT_LT(Ssim(a, c), 0.999);
  EXPECT_NEAR(PsnrDbMasked(a, c, left), 99.0, 1e-9);
  cv::Mat right = cv::Mat::zeros(64, 80, CV_8UC1);
  right.colRange(40, 80).setTo(255);
  EXPECT_NEAR(PsnrDbMasked(a, c, right), 10 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
}

TEST(Metrics, QuantileMeanSdCorrelation) {
  EXPECT_DOUBLE_EQ(Quantile({5, 1, 3, 2, 4}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Quantile({5, 1, 3, 2, 4}, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Quantile({5, 1, 3, 2, 4}, 0.1), 1.4);
  EXPECT_DOUBLE_EQ(Quantile({}, 0.1), 0.0);
  const auto [m, sd] = MeanSd({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(m, 5.0);
  EXPECT_NEAR(sd, 2.138, 1e-3);  // sample SD
  EXPECT_DOUBLE_EQ(MeanSd({3}).second, 0.0);
  EXPECT_NEAR(Correlation({1, 2, 3, 4}, {2, 4, 6, 8}), 1.0, 1e-12);
  EXPECT_NEAR(Correlation({1, 2, 3, 4}, {8, 6, 4, 2}), -1.0, 1e-12);
  EXPECT_DOUBLE_EQ(Correlation({1, 1, 1}, {1, 2, 3}), 0.0);
}

Json FakeRun(int index, int fold, const std::string& method, bool exec, bool imag, int length) {
  Json steps = Json::array();
  for (int k = 0; k < length; ++k) {
    steps.push_back({{"executed_ok", exec},
                     {"valid_in_imagination", imag},
                     {"fidelity", true},
                     {"mask_iou", exec ? 0.95 : 0.5},
                     {"centroid_err_mm", 1.0},
                     {"psnr_db", 30.0},
                     {"psnr_moved_db", 25.0}});
  }
  return {{"index", index},
          {"fold", fold},
          {"repeat", 0},
          {"scene", "paper:1:" + std::to_string(index)},
          {"method", method},
          {"plan", {{"status", "solved"}}},
          {"steps", steps},
          {"case_length", length},
          {"executed_success", exec},
          {"imagined_success", imag},
          {"in_box_executed", true},
          {"objects_packed", exec ? 1.0 : 0.5},
          {"failure_class", exec ? "" : "physics:tipped"},
          {"timing_ms", {{"plan", 10.0}, {"total", 20.0}}}};
}

TEST(Aggregate, FoldsMeanSdAndNotApplicableZeroStepsForRandom) {
  std::vector<Json> runs;
  // Fold 0: 3 of 4 executed; fold 1: 1 of 4. One 0-step case per fold.
  for (int f = 0; f < 2; ++f) {
    for (int i = 0; i < 4; ++i) {
      const int g = f * 4 + i;
      const bool ok = f == 0 ? i != 3 : i == 0;
      runs.push_back(FakeRun(g, f, "simip", ok, true, i));
      runs.push_back(FakeRun(g, f, "random", ok, false, i));
    }
  }
  const Json r = AggregateRuns(runs, 1, 4, {"simip", "random"}, 2);
  const Json& s = r["methods"]["simip"];
  EXPECT_DOUBLE_EQ(s["plan_success_executed"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["mean_sd_over_folds"]["plan_success_executed"][0].get<double>(), 0.5);
  EXPECT_NEAR(s["mean_sd_over_folds"]["plan_success_executed"][1].get<double>(), 0.35355, 1e-4);
  EXPECT_EQ(s["failure_classes"]["physics:tipped"].get<int>(), 4);
  EXPECT_EQ(s["by_length"]["0"]["cases"].get<int>(), 2);
  // random: the two 0-step cases (both executed "successes") are not applicable.
  const Json& rd = r["methods"]["random"];
  EXPECT_EQ(rd["applicable_runs"].get<int>(), 6);
  EXPECT_EQ(rd["by_length"]["0"]["cases"].get<int>(), 0);
  EXPECT_NEAR(rd["plan_success_executed"].get<double>(), 2.0 / 6.0, 1e-12);
  // Every executed step of simip is valid in imagination: agreement = executed-ok rate.
  EXPECT_NEAR(s["imagination_physics_agreement"].get<double>(),
              s["step_success_executed"].get<double>(), 1e-12);
  EXPECT_GT(s["iou_step_success_correlation"].get<double>(), 0.99);
}

}  // namespace
}  // namespace simip::loop
