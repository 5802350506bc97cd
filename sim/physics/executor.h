#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "sim/physics/world.h"

namespace simip::sim {

/// One symbolic step as the plan states it: pixels of the top view, an angle and a flip. The
/// executor never sees the planner's internal state.
struct ActionCommand {
  std::string object;  ///< name of the object to grasp
  double place_u = 0;  ///< target pixel (the imagined bbox centre), top view
  double place_v = 0;
  double rotate_deg = 0;  ///< counter-clockwise seen from above, relative to the current
                          ///< heading; with `flip`, relative to world yaw 0 (the pose
                          ///< dictionary's canonical heading)
  bool flip = false;      ///< 90° about a horizontal axis (horizontal ↔ vertical)
};

/// Gripper motion limits, in steps at the world's rate. Everything is counted in steps.
struct ExecutorOptions {
  double carry_height_m = 0.30;  ///< height of the object's lowest point while carried
  int lift_steps = 120;
  int move_steps = 240;
  int lower_max_steps = 1000;
  double lower_speed_m_per_step = 0.0015;
  int settle_steps = 720;
};

struct ExecutionResult {
  bool grasped = false;   ///< the object existed and was on the table
  bool released = false;  ///< it touched something before the lowering limit
  int steps = 0;          ///< physics steps used
  Eigen::Vector3d target_W = Eigen::Vector3d::Zero();  ///< where the object's footprint centre went
};

/// Executes one pick–turn–(flip)–place action in the world with a simulated gripper: the
/// object is held kinematically (so what it carries rides along if friction and walls let
/// it), lifted, turned, moved above the target, lowered until contact, released, and the
/// world settles. The target comes from the pixel, the top camera model and the depth image
/// of the current view: the object's footprint centre goes onto the surface point seen at the
/// pixel. Deterministic: bounded by step counts only.
ExecutionResult ExecuteAction(World& world, const ActionCommand& cmd, const Camera& top,
                              const cv::Mat& depth, const ExecutorOptions& options = {});

}  // namespace simip::sim
