#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace simip {

/// Pinhole camera, OpenCV convention: camera frame C has x right, y down, z forward; pixel
/// (u, v) has its centre at integer coordinates, u to the right, v down, (0, 0) top-left.
struct Camera {
  std::string name;
  int width = 1024;
  int height = 768;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();         ///< intrinsics, pixels
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< camera pose in world, metres
  double near_m = 0.05;                                    ///< clip range used by the renderer
  double far_m = 5.0;

  /// Pixel of a world point and its depth along the optical axis (metres); nullopt when the
  /// point is behind the camera.
  std::optional<Eigen::Vector3d> Project(const Eigen::Vector3d& p_W) const;
  /// World point seen at pixel (u, v) at optical-axis depth `depth_m`.
  Eigen::Vector3d Unproject(double u, double v, double depth_m) const;
  /// Intersection of the ray through (u, v) with the plane z = `z_W`; nullopt if parallel or
  /// behind the camera.
  std::optional<Eigen::Vector3d> IntersectPlaneZ(double u, double v, double z_W) const;

  /// Camera at `p_WC` looking at `target_W`; `up_W` fixes the roll (image up ≈ up_W).
  static Camera LookAt(std::string name, int width, int height, double fx, double fy,
                       const Eigen::Vector3d& p_WC, const Eigen::Vector3d& target_W,
                       const Eigen::Vector3d& up_W);
};

/// The default rig of docs/outputs.md: the top camera 1.0 m above the table centre (image x
/// along world +x, image down along world −y), and four elevated side cameras at azimuths
/// 45°, 135°, 225°, 315° looking at the centre. `scale` multiplies the resolution.
struct CameraRig {
  Camera top;
  Camera side[4];

  static CameraRig Default(double scale = 1.0);
};

}  // namespace simip
