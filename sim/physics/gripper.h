#pragma once

#include <Eigen/Geometry>
#include <optional>

namespace simip::sim {

/// What a ray straight down meets first, as a gripper's sensor reports it: the point, and
/// whether it is something the gripper may take (not the table, not the box). No name, no id.
struct Touch {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  bool graspable = false;
};

/// The executor's wall: everything a robot's gripper can do and sense, and nothing else. The
/// executor compiles against this type only; it never sees a world, an asset, a body's pose or a
/// name (the counterpart of the planner's Observation). The gripper frame G has its origin at
/// the contact point; its orientation is the wrist's (identity when pointing down, unturned).
class Gripper {
 public:
  virtual ~Gripper() = default;

  /// The first surface a ray straight down through (x, y) meets, or nothing.
  virtual std::optional<Touch> CastDown(double x, double y) const = 0;
  /// Commands the gripper's pose for the next physics step (a trajectory point, not a jump: the
  /// held body follows through a constraint and collides on the way).
  virtual void MoveTo(const Eigen::Isometry3d& X_WG) = 0;
  /// The gripper's commanded pose.
  virtual Eigen::Isometry3d pose() const = 0;
  /// Closes where the gripper is: holds whatever movable body a ray down through the contact
  /// point touches within 3 mm, at the touched point, in their present relative pose (no snap).
  /// False on the table, the box or nothing.
  virtual bool Grasp() = 0;
  /// It holds something (false after a release, or once the grip gave way under a collision).
  virtual bool Holding() const = 0;
  /// What it holds touches anything but what rests in it (a contact sensor).
  virtual bool HeldTouches() const = 0;
  /// Opens.
  virtual void Release() = 0;
  /// One physics step.
  virtual void Step() = 0;
  /// Steps until the world is at rest, at most `max_steps`.
  virtual void Settle(int max_steps) = 0;
  /// Physics steps taken so far.
  virtual int steps() const = 0;
};

}  // namespace simip::sim
