#include "core/camera.h"

#include <cmath>
#include <numbers>

namespace simip {

std::optional<Eigen::Vector3d> Camera::Project(const Eigen::Vector3d& p_W) const {
  return Projector(*this)(p_W);
}

Eigen::Vector3d Camera::Unproject(double u, double v, double depth_m) const {
  return Unprojector(*this)(u, v, depth_m);
}

std::optional<Eigen::Vector3d> Camera::IntersectPlaneZ(double u, double v, double z_W) const {
  const Eigen::Vector3d dir_W = X_WC.linear() * (K.inverse() * Eigen::Vector3d(u, v, 1.0));
  const Eigen::Vector3d o_W = X_WC.translation();
  if (std::abs(dir_W.z()) < 1e-12) return std::nullopt;
  const double t = (z_W - o_W.z()) / dir_W.z();
  if (t <= 0) return std::nullopt;
  return o_W + t * dir_W;
}

Camera Camera::LookAt(std::string name, int width, int height, double fx, double fy,
                      const Eigen::Vector3d& p_WC, const Eigen::Vector3d& target_W,
                      const Eigen::Vector3d& up_W) {
  Camera c;
  c.name = std::move(name);
  c.width = width;
  c.height = height;
  c.K << fx, 0, (width - 1) / 2.0, 0, fy, (height - 1) / 2.0, 0, 0, 1;
  // x_C = right = forward × up, y_C = down = forward × right.
  const Eigen::Vector3d z = (target_W - p_WC).normalized();
  Eigen::Vector3d x = z.cross(up_W);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  c.X_WC.linear() = R;
  c.X_WC.translation() = p_WC;
  return c;
}

CameraRig CameraRig::Default(double scale) {
  CameraRig rig;
  const int w = static_cast<int>(std::lround(1024 * scale));
  const int h = static_cast<int>(std::lround(768 * scale));
  const double f = 1024.0 * scale;
  // Top: image right = world +x, image down = world −y, optical axis = world −z.
  rig.top.name = "top";
  rig.top.width = w;
  rig.top.height = h;
  rig.top.K << f, 0, (w - 1) / 2.0, 0, f, (h - 1) / 2.0, 0, 0, 1;
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  rig.top.X_WC.linear() = R;
  rig.top.X_WC.translation() = Eigen::Vector3d(0, 0, 1.0);
  rig.top.near_m = 0.7;
  rig.top.far_m = 1.1;
  const double kPi = std::numbers::pi;
  for (int i = 0; i < 4; ++i) {
    const double az = (45.0 + 90.0 * i) * kPi / 180.0;
    const Eigen::Vector3d p(0.9 * std::cos(az), 0.9 * std::sin(az), 0.75);
    rig.side[i] = Camera::LookAt("side" + std::to_string(i), w, h, 0.8 * f, 0.8 * f, p,
                                 Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
    rig.side[i].near_m = 0.3;
    rig.side[i].far_m = 2.5;
  }
  return rig;
}

}  // namespace simip
