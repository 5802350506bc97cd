#include "sim/physics/executor.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace simip::sim {
namespace {

double Smooth(double t) { return t * t * (3 - 2 * t); }

/// Yaw of a pose: the heading of the object's x axis, or of its z axis when x points up.
double Yaw(const Eigen::Isometry3d& X) {
  Eigen::Vector3d ax = X.linear() * Eigen::Vector3d::UnitX();
  if (std::abs(ax.z()) > 0.7071) ax = X.linear() * Eigen::Vector3d::UnitZ();
  return std::atan2(ax.y(), ax.x());
}

Eigen::Isometry3d Interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  X.linear() = qa.slerp(t, qb).toRotationMatrix();
  X.translation() = (1 - t) * a.translation() + t * b.translation();
  return X;
}

/// Lowest z of the asset's bounds under rotation R (object frame origin at 0).
double LowestZ(const AssetDef& a, const Eigen::Matrix3d& R) {
  const Eigen::AlignedBox3d b = a.LocalBounds();
  double lo = 1e9;
  for (int i = 0; i < 8; ++i) {
    lo = std::min(lo, (R * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i))).z());
  }
  return lo;
}

/// Centre of the footprint (xy of the bounds' centre) under rotation R.
Eigen::Vector2d FootprintCentre(const AssetDef& a, const Eigen::Matrix3d& R) {
  const Eigen::Vector3d c = R * a.LocalBounds().center();
  return c.head<2>();
}

}  // namespace

ExecutionResult ExecuteAction(World& world, const ActionCommand& cmd, const Camera& top,
                              const cv::Mat& depth, const ExecutorOptions& opt) {
  ExecutionResult r;
  const int body = world.FindBody(cmd.object);
  if (body < 0) return r;
  const AssetDef& a = world.asset(body);
  if (a.is_box()) return r;
  r.grasped = true;

  const Eigen::Isometry3d start = world.Pose(body);
  const bool was_vertical =
      a.has_vertical && std::abs((start.linear() * Eigen::Vector3d::UnitX()).z()) > 0.7071;
  const bool vertical = cmd.flip ? !was_vertical : was_vertical;
  // The plan's angle is relative to the current heading, or, with a flip, to the pose
  // dictionary's canonical heading (world yaw 0) — the flipped look comes from there.
  const double yaw = (cmd.flip ? 0.0 : Yaw(start)) + cmd.rotate_deg * std::numbers::pi / 180.0;
  // Target orientation: the pose rotation (upright or flipped) then the new yaw.
  const Eigen::Matrix3d R_target =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      a.PoseOffset(vertical).linear();

  // Pixel → world: the surface under the pixel, then the ray at the height of the object's
  // top resting on that surface.
  const int u = std::clamp(static_cast<int>(std::lround(cmd.place_u)), 0, depth.cols - 1);
  const int v = std::clamp(static_cast<int>(std::lround(cmd.place_v)), 0, depth.rows - 1);
  const float d = depth.at<float>(v, u);
  const auto hit = d > 0 ? std::optional<Eigen::Vector3d>(top.Unproject(u, v, d))
                         : top.IntersectPlaneZ(cmd.place_u, cmd.place_v, 0.0);
  Eigen::Vector2d xy = hit ? Eigen::Vector2d(hit->head<2>()) : Eigen::Vector2d::Zero();
  // A pixel inside a container's opening means "into the container": align with its axis, as a
  // gripper placing into a cup would.
  double surface_z = hit ? hit->z() : 0.0;
  for (int b = 0; b < world.num_bodies(); ++b) {
    const AssetDef& ca = world.asset(b);
    if (b == body || !ca.is_container()) continue;
    const Eigen::Isometry3d X_WT = world.Pose(b);
    if ((X_WT.linear() * Eigen::Vector3d::UnitZ()).z() < 0.9) continue;
    const Eigen::Vector3d p_T = X_WT.inverse() * Eigen::Vector3d(xy.x(), xy.y(), surface_z);
    if (std::hypot(p_T.x(), p_T.y()) < ca.inner_radius() && p_T.z() > 0 && p_T.z() < ca.height) {
      xy = X_WT.translation().head<2>();
      surface_z = (X_WT * Eigen::Vector3d(0, 0, ca.bottom)).z();
      break;
    }
  }
  r.target_W = Eigen::Vector3d(xy.x(), xy.y(), surface_z);

  // What the object carries (resting in it) must not count as touching down.
  std::vector<int> carried;
  for (const std::string& n : CarriedWith(world.State(), cmd.object)) {
    if (n != cmd.object) carried.push_back(world.FindBody(n));
  }
  world.SetKinematic(body, true);
  const int steps0 = world.steps_taken();
  auto pose_at = [&](const Eigen::Matrix3d& R, const Eigen::Vector2d& centre, double low_z) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R;
    const Eigen::Vector2d off = FootprintCentre(a, R);
    X.translation() =
        Eigen::Vector3d(centre.x() - off.x(), centre.y() - off.y(), low_z - LowestZ(a, R));
    return X;
  };

  // Lift straight up.
  const Eigen::Vector2d start_xy =
      FootprintCentre(a, start.linear()) + start.translation().head<2>();
  const Eigen::Isometry3d lifted = pose_at(start.linear(), start_xy, opt.carry_height_m);
  for (int i = 1; i <= opt.lift_steps; ++i) {
    world.SetPose(body,
                  Interpolate(start, lifted, Smooth(static_cast<double>(i) / opt.lift_steps)));
    world.Step();
  }
  // Turn, flip and move above the target.
  const Eigen::Isometry3d above = pose_at(R_target, xy, opt.carry_height_m);
  for (int i = 1; i <= opt.move_steps; ++i) {
    world.SetPose(body,
                  Interpolate(lifted, above, Smooth(static_cast<double>(i) / opt.move_steps)));
    world.Step();
  }
  // Lower until contact (or until the lowest point reaches the surface seen under the pixel),
  // slowing down over the last 2 cm so that the release does not bounce.
  Eigen::Isometry3d X = above;
  const double low_target = surface_z + 0.0005;
  for (int i = 0; i < opt.lower_max_steps; ++i) {
    const double low = X.translation().z() + LowestZ(a, X.linear());
    const double speed =
        low - low_target > 0.02 ? opt.lower_speed_m_per_step : opt.lower_speed_m_per_step / 5.0;
    X.translation().z() -= std::min(speed, std::max(0.0, low - low_target) + 1e-4);
    world.SetPose(body, X);
    world.Step();
    if (world.InContact(body, carried) || low - low_target <= 0.0) {
      r.released = true;
      break;
    }
  }
  world.SetKinematic(body, false);
  world.SetVelocity(body, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  world.Settle(opt.settle_steps);
  r.steps = world.steps_taken() - steps0;
  return r;
}

}  // namespace simip::sim
