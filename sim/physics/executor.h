#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "sim/physics/world.h"

namespace simip::sim {

/// One step as a robot receives it: where to grasp, where to put the object down, a turn and a
/// flip. No names, no sizes of other objects, nothing of the planner's state.
struct ActionCommand {
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();  ///< grasp point (world, m): the gripper
                                                      ///< takes whatever a ray straight down
                                                      ///< through it hits first
  Eigen::Vector3d place_W = Eigen::Vector3d::Zero();  ///< surface point (world, m) the grasped
                                                      ///< object's footprint centre goes to
  double rotate_deg = 0;  ///< counter-clockwise seen from above, relative to the grasped
                          ///< object's heading; with `flip`, relative to world yaw 0 (the pose
                          ///< dictionary's canonical heading)
  bool flip = false;      ///< 90° about a horizontal axis (horizontal ↔ vertical)
};

/// Seeded execution noise: Gaussian on the grasp and place points (σ per axis, mm) and on the
/// final yaw (σ, degrees). Zero: exact.
struct ExecNoise {
  double pos_mm = 0;
  double yaw_deg = 0;
  uint64_t seed = 0;
  bool any() const { return pos_mm > 0 || yaw_deg > 0; }
};

/// Gripper motion limits, in steps at the world's rate. Everything is counted in steps.
struct ExecutorOptions {
  double carry_height_m = 0.30;  ///< height of the object's lowest point while carried
  int lift_steps = 120;
  int move_steps = 240;
  int lower_max_steps = 1000;
  double lower_speed_m_per_step = 0.0015;
  int settle_steps = 720;
  ExecNoise noise;
};

struct ExecutionResult {
  bool grasped = false;       ///< the ray under the grasp point hit a movable object
  int body = -1;              ///< the grasped body (State() order), -1 if none
  std::vector<int> carried;   ///< bodies resting in it when it was grasped
  bool was_vertical = false;  ///< its pose when grasped
  bool vertical = false;      ///< the pose it was put down in
  bool released = false;      ///< it touched something before the lowering limit
  int steps = 0;              ///< physics steps used
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();   ///< grasp point used (with noise)
  Eigen::Vector3d target_W = Eigen::Vector3d::Zero();  ///< where the footprint centre went
};

/// Executes one pick–turn–(flip)–place action in the world with a simulated gripper. The
/// gripper takes the body a ray straight down through the grasp point hits (Bullet ray test;
/// nothing movable there: `grasped` false, the world is untouched), holds it kinematically and
/// rigidly (what rests in it rides along if friction and walls let it), lifts it, turns and
/// flips it, moves its footprint centre above the place point, lowers it until contact,
/// releases it, and the world settles. No snapping to containers or compartments: an
/// imprecise place point is a physical outcome. Deterministic: bounded by step counts only.
ExecutionResult ExecuteAction(World& world, const ActionCommand& cmd,
                              const ExecutorOptions& options = {});

/// The world point under a top-view pixel: the surface seen there in `depth` (optical-axis
/// metres), or the table plane where the depth is empty. How a robot turns a plan's pixel
/// into a point.
Eigen::Vector3d PixelToWorld(const Camera& camera, const cv::Mat& depth, double u, double v);

}  // namespace simip::sim
