#include "core/grasp_geometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

namespace simip {

Eigen::Matrix3d WristRotation(double rotate_deg, bool flip, const Eigen::Vector3d& flip_axis_W) {
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(rotate_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  if (!flip) return turn;
  Eigen::Vector3d axis(flip_axis_W.x(), flip_axis_W.y(), 0.0);
  if (axis.norm() < 1e-9) axis = Eigen::Vector3d::UnitY();
  return turn * Eigen::AngleAxisd(std::numbers::pi / 2, axis.normalized()).toRotationMatrix();
}

Footprint FootprintOf(const std::vector<Eigen::Vector3d>& points_W) {
  Footprint f;
  if (points_W.empty()) return f;
  std::vector<cv::Point2f> xy;
  xy.reserve(points_W.size());
  for (const auto& p : points_W)
    xy.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  const cv::RotatedRect r = cv::minAreaRect(xy);
  f.centre = Eigen::Vector2d(r.center.x, r.center.y);
  // RotatedRect: `angle` turns the width side from the x axis.
  double a = r.angle * std::numbers::pi / 180.0;
  double w = r.size.width, h = r.size.height;
  if (h > w) {
    std::swap(w, h);
    a += std::numbers::pi / 2;
  }
  a = std::fmod(a, std::numbers::pi);
  if (a < 0) a += std::numbers::pi;
  f.long_angle_rad = a;
  f.long_m = w;
  f.short_m = h;
  return f;
}

Eigen::Vector3d ContactTarget(const std::vector<Eigen::Vector3d>& points_W,
                              const Eigen::Vector3d& contact_W, const Eigen::Matrix3d& R_wrist,
                              const Eigen::Vector3d& place_W) {
  if (points_W.empty()) return place_W;
  std::vector<Eigen::Vector3d> turned;
  turned.reserve(points_W.size());
  double lowest = 1e18;
  for (const auto& p : points_W) {
    turned.push_back(contact_W + R_wrist * (p - contact_W));
    lowest = std::min(lowest, turned.back().z());
  }
  const Footprint f = FootprintOf(turned);
  return contact_W + Eigen::Vector3d(place_W.x() - f.centre.x(), place_W.y() - f.centre.y(),
                                     place_W.z() - lowest);
}

Eigen::Vector3d DerivedContactTarget(const Eigen::Vector3d& place_W, double rotate_deg,
                                     const Eigen::Vector3d& grasp_W,
                                     const Eigen::Vector3d& object_W) {
  return place_W + WristRotation(rotate_deg, false, Eigen::Vector3d::Zero()) * (grasp_W - object_W);
}

}  // namespace simip
