#include "sim/render/ipm.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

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

IpmView InversePerspectiveTopView(const std::vector<View>& sides, const Camera& top) {
  const cv::Size size(top.width, top.height);
  cv::Mat acc(size, CV_32FC3, cv::Scalar::all(0));
  cv::Mat wsum(size, CV_32FC1, cv::Scalar(0));
  cv::Mat best(size, CV_32FC1, cv::Scalar(0));
  IpmView out;
  out.instance = cv::Mat::zeros(size, CV_16UC1);
  out.views = cv::Mat::zeros(size, CV_8UC1);
  const Eigen::Matrix3d top_to_plane = PlaneToPixel(top).inverse();
  for (const View& v : sides) {
    // For each output (top) pixel: the side pixel seeing the same table point, sampled
    // bilinearly (colour) and nearest (instance).
    const cv::Matx33d H = TableHomography(top, v.camera);
    const Eigen::Vector3d C = v.camera.X_WC.translation();
    if (C.z() <= 0) continue;
    const Eigen::Matrix3d& T = top_to_plane;
    const int sw = v.rgb.cols, sh = v.rgb.rows;
    for (int y = 0; y < size.height; ++y) {
      cv::Vec3f* a = acc.ptr<cv::Vec3f>(y);
      float* ws = wsum.ptr<float>(y);
      float* bw = best.ptr<float>(y);
      uint8_t* n = out.views.ptr<uint8_t>(y);
      uint16_t* id = out.instance.ptr<uint16_t>(y);
      for (int x = 0; x < size.width; ++x) {
        const double hz = H(2, 0) * x + H(2, 1) * y + H(2, 2);
        if (hz <= 0) continue;
        const double ihz = 1.0 / hz;
        const double u = (H(0, 0) * x + H(0, 1) * y + H(0, 2)) * ihz;
        const double w_ = (H(1, 0) * x + H(1, 1) * y + H(1, 2)) * ihz;
        if (!(u >= 0 && w_ >= 0 && u <= sw - 1 && w_ <= sh - 1)) continue;
        // cos θ / d² of the camera seeing the table point under this pixel.
        const double ipz = 1.0 / (T(2, 0) * x + T(2, 1) * y + T(2, 2));
        const double dx = C.x() - (T(0, 0) * x + T(0, 1) * y + T(0, 2)) * ipz;
        const double dy = C.y() - (T(1, 0) * x + T(1, 1) * y + T(1, 2)) * ipz;
        const float d2 = static_cast<float>(dx * dx + dy * dy + C.z() * C.z());
        const float inv_d = 1.0f / std::sqrt(d2);
        const float w = static_cast<float>(C.z()) * inv_d * inv_d * inv_d;
        const int u0 = std::min(static_cast<int>(u), sw - 2),
                  v0 = std::min(static_cast<int>(w_), sh - 2);
        const float fu = static_cast<float>(u - u0), fv = static_cast<float>(w_ - v0);
        const cv::Vec3b* r0 = v.rgb.ptr<cv::Vec3b>(v0) + u0;
        const cv::Vec3b* r1 = v.rgb.ptr<cv::Vec3b>(v0 + 1) + u0;
        const cv::Vec3f c = (1 - fv) * ((1 - fu) * cv::Vec3f(r0[0]) + fu * cv::Vec3f(r0[1])) +
                            fv * ((1 - fu) * cv::Vec3f(r1[0]) + fu * cv::Vec3f(r1[1]));
        a[x] += w * c;
        ws[x] += w;
        ++n[x];
        if (w > bw[x]) {
          bw[x] = w;
          if (!v.instance.empty()) {
            id[x] = v.instance.at<uint16_t>(static_cast<int>(std::lround(w_)),
                                            static_cast<int>(std::lround(u)));
          }
        }
      }
    }
  }
  out.rgb.create(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    const cv::Vec3f* a = acc.ptr<cv::Vec3f>(y);
    const float* ws = wsum.ptr<float>(y);
    cv::Vec3b* o = out.rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size.width; ++x) {
      const cv::Vec3f c = ws[x] > 0 ? a[x] / ws[x] : cv::Vec3f(0, 0, 0);
      o[x] = cv::Vec3b(cv::saturate_cast<uint8_t>(c[0]), cv::saturate_cast<uint8_t>(c[1]),
                       cv::saturate_cast<uint8_t>(c[2]));
    }
  }
  return out;
}

}  // namespace simip::sim
