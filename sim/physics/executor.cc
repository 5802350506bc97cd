#include "sim/physics/executor.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"

namespace simip::sim {
namespace {

double Smooth(double t) { return t * t * (3 - 2 * t); }

Eigen::Isometry3d At(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = p;
  return X;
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

ExecutionResult ExecuteAction(Gripper& gripper, const GripperCommand& cmd,
                              const ExecutorOptions& opt) {
  ExecutionResult r;
  const int steps0 = gripper.steps();
  Rng rng(opt.noise.seed);
  const double sp = opt.noise.pos_mm / 1000.0;
  Eigen::Vector3d grasp = cmd.grasp_W, target = cmd.place_gripper_W;
  double wrist_deg = cmd.rotate_deg;
  if (opt.noise.any()) {
    grasp.x() += sp * rng.Gaussian();
    grasp.y() += sp * rng.Gaussian();
    target.x() += sp * rng.Gaussian();
    target.y() += sp * rng.Gaussian();
    wrist_deg += opt.noise.yaw_deg * rng.Gaussian();
  }
  r.grasp_W = grasp;
  const std::optional<Touch> touch = gripper.CastDown(grasp.x(), grasp.y());
  if (!touch || !touch->graspable) return r;
  const Eigen::Vector3d contact = touch->p_W;
  r.contact_W = contact;
  gripper.MoveTo(At(contact, Eigen::Quaterniond::Identity()));
  if (!gripper.Grasp()) return r;
  r.grasped = true;
  // The wrist's noise turns what it holds; the target does not follow (a robot does not know
  // its own error).
  const Eigen::Quaterniond q_end(WristRotation(wrist_deg, cmd.flip, cmd.flip_axis_W));
  const double release_z = target.z() + std::max(0.0, cmd.release_height_m);
  const double carry = std::max({opt.carry_height_m, contact.z() + 0.05, release_z + 0.05});
  r.target_W = Eigen::Vector3d(target.x(), target.y(), release_z);

  const Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  auto follow = [&](const Eigen::Isometry3d& X) {
    gripper.MoveTo(X);
    gripper.Step();
    if (!gripper.Holding()) r.lost_grip = true;
    return !r.lost_grip;
  };
  bool holding = true;
  // Lift straight up.
  const Eigen::Vector3d lifted(contact.x(), contact.y(), carry);
  for (int i = 1; i <= opt.lift_steps && holding; ++i) {
    const double t = Smooth(static_cast<double>(i) / opt.lift_steps);
    holding = follow(At((1 - t) * contact + t * lifted, q0));
  }
  // Carry above the target, turning and rolling about the contact point on the way.
  const Eigen::Vector3d above(target.x(), target.y(), carry);
  for (int i = 1; i <= opt.move_steps && holding; ++i) {
    const double t = Smooth(static_cast<double>(i) / opt.move_steps);
    holding = follow(At((1 - t) * lifted + t * above, q0.slerp(t, q_end)));
  }
  // Descend, slowing over the last 2 cm, until the release height or until what it holds
  // touches down (felt as a contact, or as a grip that gives way when it meets something).
  Eigen::Vector3d p = above;
  for (int i = 0; i < opt.lower_max_steps && holding; ++i) {
    const double left = p.z() - release_z;
    if (left <= 0.0) {
      r.released = true;
      break;
    }
    const double speed =
        left > 0.02 ? opt.lower_speed_m_per_step : opt.lower_speed_m_per_step / 5.0;
    p.z() -= std::min(speed, left);
    gripper.MoveTo(At(p, q_end));
    gripper.Step();
    if (!gripper.Holding() || gripper.HeldTouches()) {
      r.released = true;
      r.touched_down = true;
      break;
    }
  }
  gripper.Release();
  gripper.Settle(opt.settle_steps);
  r.steps = gripper.steps() - steps0;
  return r;
}

}  // namespace simip::sim
