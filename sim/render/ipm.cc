#include "sim/render/ipm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <thread>

namespace simip::sim {
namespace {

/// Table plane (x, y, 1) → pixel of `c`.
Eigen::Matrix3d PlaneToPixel(const Camera& c) {
  const Eigen::Isometry3d X_CW = c.X_WC.inverse();
  Eigen::Matrix3d A;
  A.col(0) = X_CW.linear().col(0);
  A.col(1) = X_CW.linear().col(1);
  A.col(2) = X_CW.translation();
  return c.K * A;
}

}  // namespace

cv::Matx33d TableHomography(const Camera& from, const Camera& to) {
  const Eigen::Matrix3d H = PlaneToPixel(to) * PlaneToPixel(from).inverse();
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = H(r, c) / H(2, 2);
  }
  return out;
}

std::vector<Camera> CamerasOf(const std::vector<View>& views) {
  std::vector<Camera> cams;
  for (const View& v : views) cams.push_back(v.camera);
  return cams;
}

IpmView InversePerspectiveTopView(const std::vector<View>& sides, const Camera& top) {
  return IpmMapper(CamerasOf(sides), top).Map(sides);
}

IpmMapper::IpmMapper(const std::vector<Camera>& sides, const Camera& top)
    : size_(top.width, top.height) {
  const Eigen::Matrix3d T = PlaneToPixel(top).inverse();
  cv::Mat best_w(size_, CV_32FC1, cv::Scalar(0));
  cv::Mat wsum(size_, CV_32FC1, cv::Scalar(0));
  best_ = cv::Mat::zeros(size_, CV_8UC1);
  views_ = cv::Mat::zeros(size_, CV_8UC1);
  // Per view, only needed here: sampling maps, cos θ / d² weights, nearest source pixel
  // (y·width + x, −1 where unseen).
  std::vector<cv::Mat> mapx(sides.size()), mapy(sides.size()), weight(sides.size()),
      nearest(sides.size());
  views_map_.resize(sides.size());
  for (size_t k = 0; k < sides.size(); ++k) {
    const Camera& cam = sides[k];
    PerView& pv = views_map_[k];
    mapx[k] = cv::Mat(size_, CV_32FC1, cv::Scalar(-1));
    mapy[k] = cv::Mat(size_, CV_32FC1, cv::Scalar(-1));
    weight[k] = cv::Mat::zeros(size_, CV_32FC1);
    nearest[k] = cv::Mat(size_, CV_32SC1, cv::Scalar(-1));
    const Eigen::Vector3d C = cam.X_WC.translation();
    if (C.z() <= 0) continue;
    const cv::Matx33d H = TableHomography(top, cam);
    const int sw = cam.width, sh = cam.height;
    int x0 = size_.width, y0 = size_.height, x1 = -1, y1 = -1;
    for (int y = 0; y < size_.height; ++y) {
      float* mx = mapx[k].ptr<float>(y);
      float* my = mapy[k].ptr<float>(y);
      float* w = weight[k].ptr<float>(y);
      int32_t* nn = nearest[k].ptr<int32_t>(y);
      float* bw = best_w.ptr<float>(y);
      float* ws = wsum.ptr<float>(y);
      uint8_t* b = best_.ptr<uint8_t>(y);
      uint8_t* n = views_.ptr<uint8_t>(y);
      for (int x = 0; x < size_.width; ++x) {
        const double hz = H(2, 0) * x + H(2, 1) * y + H(2, 2);
        if (hz <= 0) continue;
        const double u = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) / hz;
        const double v = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / hz;
        if (!(u >= 0 && v >= 0 && u <= sw - 1 && v <= sh - 1)) continue;
        const double ipz = 1.0 / (T(2, 0) * x + T(2, 1) * y + T(2, 2));
        const double dx = C.x() - (T(0, 0) * x + T(0, 1) * y + T(0, 2)) * ipz;
        const double dy = C.y() - (T(1, 0) * x + T(1, 1) * y + T(1, 2)) * ipz;
        const float d2 = static_cast<float>(dx * dx + dy * dy + C.z() * C.z());
        const float inv_d = 1.0f / std::sqrt(d2);
        const float wt = static_cast<float>(C.z()) * inv_d * inv_d * inv_d;
        mx[x] = static_cast<float>(u);
        my[x] = static_cast<float>(v);
        w[x] = wt;
        ws[x] += wt;
        nn[x] = static_cast<int32_t>(std::lround(v)) * sw + static_cast<int32_t>(std::lround(u));
        ++n[x];
        if (wt > bw[x]) {
          bw[x] = wt;
          b[x] = static_cast<uint8_t>(k + 1);
        }
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
    pv.roi = x1 >= 0 ? cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1) : cv::Rect();
  }
  // Normalised weights, then in 1/256 with the rounding remainder given to the best view so
  // they sum to exactly 256.
  std::vector<cv::Mat> q(sides.size());
  for (size_t k = 0; k < sides.size(); ++k) {
    cv::divide(weight[k], cv::max(wsum, 1e-30f), weight[k]);
    weight[k].convertTo(q[k], CV_16UC1, 256.0);
  }
  for (int y = 0; y < size_.height; ++y) {
    const uint8_t* b = best_.ptr<uint8_t>(y);
    for (int x = 0; x < size_.width; ++x) {
      if (!b[x]) continue;
      int sum = 0;
      for (const cv::Mat& m : q) sum += m.at<uint16_t>(y, x);
      q[static_cast<size_t>(b[x] - 1)].at<uint16_t>(y, x) =
          static_cast<uint16_t>(q[static_cast<size_t>(b[x] - 1)].at<uint16_t>(y, x) + 256 - sum);
    }
  }
  // Labels: the best view's nearest source pixel, packed with the view's number.
  CV_Assert(sides.size() < 255);
  source_ = cv::Mat::zeros(size_, CV_32SC1);
  for (int y = 0; y < size_.height; ++y) {
    const uint8_t* b = best_.ptr<uint8_t>(y);
    int32_t* src = source_.ptr<int32_t>(y);
    for (int x = 0; x < size_.width; ++x) {
      if (!b[x]) continue;
      const int32_t i = nearest[static_cast<size_t>(b[x] - 1)].at<int32_t>(y, x);
      CV_Assert(i >= 0 && i <= kIndexMask);
      src[x] = (static_cast<int32_t>(b[x]) << kIndexBits) | i;
    }
  }
  for (size_t k = 0; k < sides.size(); ++k) {
    PerView& pv = views_map_[k];
    if (pv.roi.area() == 0) continue;
    cv::convertMaps(mapx[k](pv.roi), mapy[k](pv.roi), pv.map1, pv.map2, CV_16SC2);
    pv.weight3.create(pv.roi.height, 3 * pv.roi.width, CV_16UC1);
    for (int y = 0; y < pv.roi.height; ++y) {
      const uint16_t* w = q[k].ptr<uint16_t>(y + pv.roi.y) + pv.roi.x;
      uint16_t* w3 = pv.weight3.ptr<uint16_t>(y);
      for (int x = 0; x < pv.roi.width; ++x) w3[3 * x] = w3[3 * x + 1] = w3[3 * x + 2] = w[x];
    }
  }
}

cv::Mat IpmMapper::CoveragePicture() const {
  static const cv::Vec3b kColours[] = {{40, 40, 230}, {40, 200, 40}, {230, 90, 30}, {30, 220, 230}};
  cv::Mat out = cv::Mat::zeros(size_, CV_8UC3);
  for (int y = 0; y < size_.height; ++y) {
    const uint8_t* b = best_.ptr<uint8_t>(y);
    const uint8_t* n = views_.ptr<uint8_t>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size_.width; ++x) {
      if (!b[x]) continue;
      const double scale = CoverageBrightness(n[x], static_cast<int>(views_map_.size()));
      const cv::Vec3b& c = kColours[(b[x] - 1) % 4];
      for (int ch = 0; ch < 3; ++ch) o[x][ch] = static_cast<uint8_t>(std::lround(c[ch] * scale));
    }
  }
  return out;
}

double IpmMapper::CoverageBrightness(int seen_by, int cameras) {
  if (seen_by <= 0) return 0.0;
  if (cameras <= 1) return 1.0;
  return 0.4 + 0.6 * (seen_by - 1) / (cameras - 1);
}

IpmView IpmMapper::Map(const std::vector<View>& sides) const {
  CV_Assert(sides.size() == views_map_.size());
  IpmView out;
  out.instance = cv::Mat::zeros(size_, CV_16UC1);
  out.views = views_.clone();
  out.rgb.create(size_, CV_8UC3);
  for (const View& v : sides) {
    CV_Assert(v.rgb.type() == CV_8UC3);
    CV_Assert(v.instance.empty() || (v.instance.type() == CV_16UC1 && v.instance.isContinuous()));
  }
  // Output rows [y0, y1): each view's remap and weighted sum over those rows, then the colour
  // and the labels. Bands touch disjoint pixels, so the result does not depend on the split.
  const auto band = [&](int y0, int y1) {
    // Channel sums in 1/256: at most 256 · 255 per channel, so 16 bits hold them.
    cv::Mat acc(y1 - y0, 3 * size_.width, CV_16UC1, cv::Scalar(0));
    cv::Mat warped;
    for (size_t k = 0; k < sides.size(); ++k) {
      const PerView& pv = views_map_[k];
      const int r0 = std::max(y0, pv.roi.y), r1 = std::min(y1, pv.roi.y + pv.roi.height);
      if (pv.roi.area() == 0 || r0 >= r1) continue;
      const cv::Range rows(r0 - pv.roi.y, r1 - pv.roi.y);
      cv::remap(sides[k].rgb, warped, pv.map1.rowRange(rows), pv.map2.rowRange(rows),
                cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      const int n = 3 * pv.roi.width;
      for (int y = r0; y < r1; ++y) {
        const uint8_t* src = warped.ptr<uint8_t>(y - r0);
        const uint16_t* w = pv.weight3.ptr<uint16_t>(y - pv.roi.y);
        uint16_t* a = acc.ptr<uint16_t>(y - y0) + 3 * pv.roi.x;
        for (int i = 0; i < n; ++i) a[i] = static_cast<uint16_t>(a[i] + w[i] * src[i]);
      }
    }
    for (int y = y0; y < y1; ++y) {
      const uint16_t* a = acc.ptr<uint16_t>(y - y0);
      uint8_t* o = out.rgb.ptr<uint8_t>(y);
      for (int i = 0; i < 3 * size_.width; ++i) o[i] = static_cast<uint8_t>((a[i] + 128u) >> 8);
      const int32_t* src = source_.ptr<int32_t>(y);
      uint16_t* id = out.instance.ptr<uint16_t>(y);
      for (int x = 0; x < size_.width; ++x) {
        if (!src[x]) continue;
        const cv::Mat& inst = sides[static_cast<size_t>((src[x] >> kIndexBits) - 1)].instance;
        if (!inst.empty())
          id[x] = reinterpret_cast<const uint16_t*>(inst.data)[src[x] & kIndexMask];
      }
    }
  };
  // Two bands on two threads: the remaps are most of the time.
  const int mid = size_.height / 2;
  std::thread other(band, mid, size_.height);
  band(0, mid);
  other.join();
  return out;
}

std::vector<cv::Mat> IpmMapper::Warp(const std::vector<View>& sides) const {
  CV_Assert(sides.size() == views_map_.size());
  std::vector<cv::Mat> out(sides.size());
  for (size_t k = 0; k < sides.size(); ++k) {
    const PerView& pv = views_map_[k];
    out[k] = cv::Mat::zeros(size_, CV_8UC3);
    if (pv.roi.area() == 0) continue;
    cv::Mat warped;
    cv::remap(sides[k].rgb, warped, pv.map1, pv.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    // Black where the view's weight is zero (inside its box but not seen).
    for (int y = 0; y < pv.roi.height; ++y) {
      const uint16_t* w = pv.weight3.ptr<uint16_t>(y);
      uint8_t* px = warped.ptr<uint8_t>(y);
      for (int i = 0; i < 3 * pv.roi.width; ++i)
        if (!w[i]) px[i] = 0;
    }
    warped.copyTo(out[k](pv.roi));
  }
  return out;
}

}  // namespace simip::sim
