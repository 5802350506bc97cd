#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "sim/spec/asset.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {

/// Physical table top: z = 0, centred at the origin (half sizes, metres).
constexpr double kTableHalfXPhys = 0.55;
constexpr double kTableHalfYPhys = 0.41;

/// Physics settings. Every number is in SI units; steps are counted, never timed.
struct WorldOptions {
  double step_hz = 240.0;
  double gravity = 9.81;
  int settle_max_steps = 2400;  ///< 10 s simulated
  int settle_min_steps = 24;
  int settle_quiet_steps = 12;    ///< consecutive quiet steps that count as settled
  double settle_lin_vel = 0.004;  ///< m/s
  double settle_ang_vel = 0.05;   ///< rad/s
  double margin = 0.001;          ///< collision margin, m
  double linear_damping = 0.05;
  double angular_damping = 0.1;
  double spinning_friction = 0.002;
};

/// The state of one body read back from physics.
struct BodyState {
  std::string name;  ///< object name, or the box asset name for the box
  std::string asset;
  int id = 0;  ///< instance id used by the renderer (box = 1, objects 2…)
  ObjectClass cls = ObjectClass::kNone;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< object frame in world
  bool vertical = false;    ///< the object's long axis is closer to vertical than horizontal
  bool inside_box = false;  ///< within the box's inner walls, below the rim (+ 2 cm)
  std::string container;    ///< "box_a/compartment_2", an object name, or ""
  bool on_table = true;     ///< false if it fell off the table
  bool is_box = false;
  int container_body = -1;  ///< index (State() order) of `container` when it is an object
  double lin_speed = 0;     ///< m/s
  double ang_speed = 0;     ///< rad/s
};

/// What a ray straight down hits first: a body (index in State() order), the table, or
/// nothing.
struct RayHit {
  int body = -1;       ///< -1: no body
  bool table = false;  ///< the table top was hit first
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  bool hit() const { return body >= 0 || table; }
};

/// Result of World::Settle.
struct SettleResult {
  int steps = 0;
  bool settled = false;
};

/// What a scene is *doing*: a Bullet world built from a SceneSpec. Rebuilding a world from
/// the same spec gives bit-identical states after the same number of steps.
class World {
 public:
  World(const SceneSpec& scene, const AssetCatalogue& catalogue, const WorldOptions& options = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Steps until every dynamic body is quiet for `settle_quiet_steps` steps, or
  /// `settle_max_steps` is reached.
  SettleResult Settle();
  SettleResult Settle(int max_steps);
  void Step(int n = 1);
  int steps_taken() const;

  /// The box first, then the objects in scene order.
  std::vector<BodyState> State() const;
  const std::string& box_name() const;
  const AssetCatalogue& catalogue() const;

  /// Read-only body access for the judge, the gripper and tests (sim/ only; the executor never
  /// sees it). Index into State() order. Nothing here moves a body.
  int num_bodies() const;
  int FindBody(const std::string& name) const;  ///< -1 if none
  const AssetDef& asset(int body) const;
  Eigen::Isometry3d Pose(int body) const;
  Eigen::Vector3d LinearVelocity(int body) const;
  Eigen::Vector3d AngularVelocity(int body) const;
  /// True if the body touches any other body or the table (contact distance ≤ 1 mm), not
  /// counting the bodies in `ignore` (e.g. what it carries).
  bool InContact(int body, const std::vector<int>& ignore = {}) const;

  /// The gripper's body (for WorldGripper): a kinematic point without collision, moved by
  /// MoveGripper along a trajectory (Bullet derives its velocity from the step's motion).
  /// AttachGripper holds `body` to it by a fixed constraint in their present relative pose (in the
  /// bodies' centre-of-mass frames); the constraint gives way above `break_impulse` N·s per step.
  void MoveGripper(const Eigen::Isometry3d& X_WG);
  Eigen::Isometry3d GripperPose() const;
  void AttachGripper(int body, double break_impulse);
  void DetachGripper();
  /// The constraint exists and has not given way.
  bool GripperHolds() const;
  double dt() const;
  /// Casts a ray straight down through (x, y) from 2 m above the table (Bullet ray test), not
  /// counting the bodies in `ignore` — how a gripper finds what is under a point.
  RayHit RayDown(double x, double y, const std::vector<int>& ignore = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The state of the body called `name`, or null.
const BodyState* FindBody(const std::vector<BodyState>& states, const std::string& name);

/// `name` and everything resting in it, directly or through a chain of containers.
std::vector<std::string> CarriedWith(const std::vector<BodyState>& states, const std::string& name);
/// Body indices (State() order) resting in `body`, directly or through a chain of containers;
/// `body` itself not included.
std::vector<int> CarriedBodies(const std::vector<BodyState>& states, int body);

/// Computes inside_box / container / vertical / on_table for `states` from geometry alone.
void ClassifyContainment(std::vector<BodyState>& states, const AssetCatalogue& catalogue);

}  // namespace simip::sim
