#pragma once

#include <vector>

#include "sim/physics/gripper.h"
#include "sim/physics/world.h"

namespace simip::sim {

/// Settings of the simulated gripper.
struct GripperOptions {
  /// The grip gives way when the constraint needs more than this force (N) in one step: a
  /// suction cup's hold, so a carry that rams a wall drops what it carries instead of pushing
  /// through it.
  double hold_force_n = 40.0;
  /// Grasp reach: the ray's hit must be within this distance below the contact point (m).
  double reach_m = 0.003;
};

/// The Gripper of a simulated World: the only bridge between the executor and the world's truth.
/// It alone turns gripper commands into physics; what it held (a body index) is recorded for the
/// loop's judge, never handed to the executor.
class WorldGripper final : public Gripper {
 public:
  explicit WorldGripper(World& world, const GripperOptions& options = {});

  std::optional<Touch> CastDown(double x, double y) const override;
  void MoveTo(const Eigen::Isometry3d& X_WG) override;
  Eigen::Isometry3d pose() const override;
  bool Grasp() override;
  bool Holding() const override;
  bool HeldTouches() const override;
  void Release() override;
  void Step() override;
  void Settle(int max_steps) override;
  int steps() const override;

  /// The judge's side: the body the last Grasp() took (State() order), -1 if none, and the
  /// bodies resting in it at that moment.
  int held_body() const { return held_; }
  const std::vector<int>& carried() const { return carried_; }

 private:
  World& world_;
  GripperOptions options_;
  int held_ = -1;
  bool holding_ = false;
  std::vector<int> carried_;
};

}  // namespace simip::sim
