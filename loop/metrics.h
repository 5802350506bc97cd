#pragma once

#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace simip::loop {

/// Intersection over union of two binary masks (non-zero = set); 1 when both are empty.
double MaskIou(const cv::Mat& a, const cv::Mat& b);
/// Distance between mask centroids in pixels; -1 when either mask is empty.
double CentroidDistancePx(const cv::Mat& a, const cv::Mat& b);
/// Peak signal-to-noise ratio of two 8-bit images of the same size, dB (99 when identical).
double PsnrDb(const cv::Mat& a, const cv::Mat& b);
/// Structural similarity (Wang et al. 2004: 11×11 Gaussian window, σ 1.5, K1 0.01, K2 0.03,
/// peak 255) of two images of one size and type, the mean over pixels (those of `mask` when
/// given) and channels; 1 = equal.
double Ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask = {});
/// PSNR over the pixels of `mask` (CV_8UC1) only; 99 when they are equal there.
double PsnrDbMasked(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask);
/// Median of `v` (0 when empty); `v` is reordered.
double Median(std::vector<double> v);
/// The q-quantile (0…1) of `v` by linear interpolation (0 when empty).
double Quantile(std::vector<double> v, double q);
/// Mean and sample standard deviation (0 for fewer than two values).
std::pair<double, double> MeanSd(const std::vector<double>& v);
/// Pearson correlation of two equally long series (0 when undefined).
double Correlation(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace simip::loop
