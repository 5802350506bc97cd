#pragma once

#include <Eigen/Geometry>
#include <vector>

namespace simip {

/// Release clearance when a plan states none: the gripper opens this far above the height at
/// which the planner expects the object to rest (m).
constexpr double kDefaultReleaseHeightM = 0.005;

/// The wrist's turn during a carry, about the contact point: with `flip`, first a roll of +90°
/// about the horizontal `flip_axis_W` (normalised; its z is ignored), then a turn of
/// `rotate_deg` (counter-clockwise seen from above) about the vertical.
Eigen::Matrix3d WristRotation(double rotate_deg, bool flip, const Eigen::Vector3d& flip_axis_W);

/// Where the gripper's contact point must go so that a rigid body with points `points_W`
/// (world, m, as seen at the grasp), held at `contact_W` and turned by `R_wrist` about it, ends
/// with the centre of its points' footprint (the centre of their smallest-area rectangle in xy)
/// over `place_W` and its lowest point at `place_W.z()`.
Eigen::Vector3d ContactTarget(const std::vector<Eigen::Vector3d>& points_W,
                              const Eigen::Vector3d& contact_W, const Eigen::Matrix3d& R_wrist,
                              const Eigen::Vector3d& place_W);

/// The rule for a plan that states only where it believed the object was: the contact point
/// goes to `place_W + Rz(rotate_deg) · (grasp_W − object_W)`, the object's reference point
/// (`object_W`, its footprint centre on its support) onto `place_W` and the offset turned with
/// the wrist. Exact for a rigid turn about the vertical.
Eigen::Vector3d DerivedContactTarget(const Eigen::Vector3d& place_W, double rotate_deg,
                                     const Eigen::Vector3d& grasp_W,
                                     const Eigen::Vector3d& object_W);

/// Footprint of a point set in xy: the centre, the direction of the long side (radians, in
/// [0, π)) and the side lengths (long, short) of its smallest-area enclosing rectangle.
struct Footprint {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double long_angle_rad = 0;
  double long_m = 0, short_m = 0;
};
Footprint FootprintOf(const std::vector<Eigen::Vector3d>& points_W);

}  // namespace simip
