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

/// Camera::Unproject for many pixels of one camera: K's inverse computed once. Gives exactly
/// the points Unproject gives (Unproject is this).
class Unprojector {
 public:
  explicit Unprojector(const Camera& camera) : K_inv_(camera.K.inverse()), X_WC_(camera.X_WC) {}
  Eigen::Vector3d operator()(double u, double v, double depth_m) const {
    const Eigen::Vector3d ray_C = K_inv_ * Eigen::Vector3d(u, v, 1.0);
    return X_WC_ * (ray_C * depth_m);
  }

 private:
  Eigen::Matrix3d K_inv_;
  Eigen::Isometry3d X_WC_;
};

/// Camera::Project for many points of one camera: the camera's inverse pose computed once.
/// Gives exactly what Project gives (Project is this).
class Projector {
 public:
  explicit Projector(const Camera& camera) : X_CW_(camera.X_WC.inverse()), K_(camera.K) {}
  std::optional<Eigen::Vector3d> operator()(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d p_C = X_CW_ * p_W;
    if (p_C.z() <= 1e-9) return std::nullopt;
    const Eigen::Vector3d uvw = K_ * p_C;
    return Eigen::Vector3d(uvw.x() / uvw.z(), uvw.y() / uvw.z(), p_C.z());
  }

 private:
  Eigen::Isometry3d X_CW_;
  Eigen::Matrix3d K_;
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
