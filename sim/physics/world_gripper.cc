#include "sim/physics/world_gripper.h"

namespace simip::sim {

WorldGripper::WorldGripper(World& world, const GripperOptions& options)
    : world_(world), options_(options) {}

std::optional<Touch> WorldGripper::CastDown(double x, double y) const {
  const RayHit hit = world_.RayDown(x, y);
  if (!hit.hit()) return std::nullopt;
  Touch t;
  t.p_W = hit.p_W;
  t.graspable = hit.body >= 0 && !world_.asset(hit.body).is_box();
  return t;
}

void WorldGripper::MoveTo(const Eigen::Isometry3d& X_WG) { world_.MoveGripper(X_WG); }

Eigen::Isometry3d WorldGripper::pose() const { return world_.GripperPose(); }

bool WorldGripper::Grasp() {
  Release();
  held_ = -1;
  carried_.clear();
  const Eigen::Vector3d p = pose().translation();
  const RayHit hit = world_.RayDown(p.x(), p.y());
  if (hit.body < 0 || world_.asset(hit.body).is_box()) return false;
  if (std::abs(hit.p_W.z() - p.z()) > options_.reach_m) return false;
  held_ = hit.body;
  carried_ = CarriedBodies(world_.State(), held_);
  world_.AttachGripper(held_, options_.hold_force_n * world_.dt());
  holding_ = true;
  return true;
}

bool WorldGripper::Holding() const { return holding_ && world_.GripperHolds(); }

bool WorldGripper::HeldTouches() const { return Holding() && world_.InContact(held_, carried_); }

void WorldGripper::Release() {
  world_.DetachGripper();
  holding_ = false;
}

void WorldGripper::Step() { world_.Step(); }

void WorldGripper::Settle(int max_steps) { world_.Settle(max_steps); }

int WorldGripper::steps() const { return world_.steps_taken(); }

}  // namespace simip::sim
