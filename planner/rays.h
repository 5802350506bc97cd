#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "core/camera.h"

namespace simip::planner {

/// A viewing ray: its points on planes z = h, and their optical-axis depth (the direction's
/// camera-frame z is 1, so depth is the ray parameter).
struct Ray {
  Eigen::Vector3d c, d;
  bool valid() const { return std::abs(d.z()) > 1e-9; }
  double DepthAt(double h) const { return (h - c.z()) / d.z(); }
  Eigen::Vector2d At(double h) const { return c.head<2>() + DepthAt(h) * d.head<2>(); }
};

/// The rays of a camera, with K⁻¹ computed once.
class Rays {
 public:
  explicit Rays(const Camera& camera)
      : m_(camera.X_WC.linear() * camera.K.inverse()), c_(camera.X_WC.translation()) {}
  Ray Through(cv::Point2d px) const { return {c_, m_ * Eigen::Vector3d(px.x, px.y, 1.0)}; }

 private:
  Eigen::Matrix3d m_;
  Eigen::Vector3d c_;
};

}  // namespace simip::planner
