#include "loop/metrics.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace simip::loop {

double MaskIou(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero((a != 0) & (b != 0));
  const int uni = cv::countNonZero((a != 0) | (b != 0));
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

double CentroidDistancePx(const cv::Mat& a, const cv::Mat& b) {
  const cv::Moments ma = cv::moments(a != 0, true), mb = cv::moments(b != 0, true);
  if (ma.m00 == 0 || mb.m00 == 0) return -1;
  return std::hypot(ma.m10 / ma.m00 - mb.m10 / mb.m00, ma.m01 / ma.m00 - mb.m01 / mb.m00);
}

double PsnrDb(const cv::Mat& a, const cv::Mat& b) {
  const double mse = cv::norm(a, b, cv::NORM_L2SQR) / static_cast<double>(a.total() * a.channels());
  if (mse <= 1e-12) return 99.0;
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = (m + *std::max_element(v.begin(), v.begin() + mid)) / 2;
  return m;
}

}  // namespace simip::loop
