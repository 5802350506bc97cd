#include "sim/physics/executor.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "core/rng.h"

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

Eigen::Vector3d PixelToWorld(const Camera& camera, const cv::Mat& depth, double u, double v) {
  const int iu = std::clamp(static_cast<int>(std::lround(u)), 0, depth.cols - 1);
  const int iv = std::clamp(static_cast<int>(std::lround(v)), 0, depth.rows - 1);
  const float d = depth.empty() ? 0.f : depth.at<float>(iv, iu);
  if (d > 0) return camera.Unproject(u, v, d);
  if (auto p = camera.IntersectPlaneZ(u, v, 0.0)) return *p;
  return Eigen::Vector3d::Zero();
}

ExecutionResult ExecuteAction(World& world, const ActionCommand& cmd, const ExecutorOptions& opt) {
  ExecutionResult r;
  Rng rng(opt.noise.seed);
  const double sp = opt.noise.pos_mm / 1000.0;
  Eigen::Vector3d grasp = cmd.grasp_W, place = cmd.place_W;
  double yaw_noise = 0;
  if (opt.noise.any()) {
    grasp.x() += sp * rng.Gaussian();
    grasp.y() += sp * rng.Gaussian();
    place.x() += sp * rng.Gaussian();
    place.y() += sp * rng.Gaussian();
    yaw_noise = opt.noise.yaw_deg * rng.Gaussian() * std::numbers::pi / 180.0;
  }
  r.grasp_W = grasp;
  const RayHit hit = world.RayDown(grasp.x(), grasp.y());
  if (hit.body < 0 || world.asset(hit.body).is_box()) return r;
  const int body = hit.body;
  const AssetDef& a = world.asset(body);
  r.grasped = true;
  r.body = body;

  const Eigen::Isometry3d start = world.Pose(body);
  const bool was_vertical =
      a.has_vertical && std::abs((start.linear() * Eigen::Vector3d::UnitX()).z()) > 0.7071;
  const bool vertical = cmd.flip ? !was_vertical : was_vertical;
  r.was_vertical = was_vertical;
  r.vertical = vertical;
  // The plan's angle is relative to the current heading, or, with a flip, to the pose
  // dictionary's canonical heading (world yaw 0) — the flipped look comes from there.
  const double yaw =
      (cmd.flip ? 0.0 : Yaw(start)) + cmd.rotate_deg * std::numbers::pi / 180.0 + yaw_noise;
  // Target orientation: the pose rotation (upright or flipped) then the new yaw.
  const Eigen::Matrix3d R_target =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      a.PoseOffset(vertical).linear();
  const Eigen::Vector2d xy = place.head<2>();
  const double surface_z = place.z();
  r.target_W = Eigen::Vector3d(xy.x(), xy.y(), surface_z);

  // What the object carries (resting in it) must not count as touching down.
  const std::vector<int> carried = CarriedBodies(world.State(), body);
  r.carried = carried;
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
