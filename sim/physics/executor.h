#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>

#include "core/camera.h"
#include "core/grasp_geometry.h"
#include "sim/physics/gripper.h"

namespace simip::sim {

/// One step as a robot receives it: gripper poses only. No names, no sizes, no object poses,
/// nothing of the planner's state.
struct GripperCommand {
  /// Where the gripper goes down (world, m): it touches what a ray straight down through this
  /// point's xy meets first; that touched point is the contact point.
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();
  /// Where the contact point goes (world, m) when the object rests where the plan expects it.
  Eigen::Vector3d place_gripper_W = Eigen::Vector3d::Zero();
  /// Wrist turn about the vertical through the contact point, degrees, counter-clockwise seen
  /// from above (after the flip's roll, when there is one).
  double rotate_deg = 0;
  /// A roll of +90° about the horizontal `flip_axis_W` through the contact point.
  bool flip = false;
  Eigen::Vector3d flip_axis_W = Eigen::Vector3d::UnitY();
  /// The gripper opens this far above `place_gripper_W` (or where what it holds touches down).
  double release_height_m = kDefaultReleaseHeightM;
};

/// Seeded execution noise on the gripper: Gaussian on the grasp and place points (σ per axis,
/// mm) and on the wrist turn (σ, degrees). Zero: exact.
struct ExecNoise {
  double pos_mm = 0;
  double yaw_deg = 0;
  uint64_t seed = 0;
  bool any() const { return pos_mm > 0 || yaw_deg > 0; }
};

/// Gripper motion, counted in physics steps at the world's rate.
struct ExecutorOptions {
  double carry_height_m = 0.30;  ///< height of the contact point while carried
  int lift_steps = 120;
  int move_steps = 240;  ///< carry to above the target, turning (and rolling) on the way
  int lower_max_steps = 1000;
  double lower_speed_m_per_step = 0.0015;  ///< a fifth of it over the last 2 cm
  int settle_steps = 720;
  ExecNoise noise;
};

struct ExecutionResult {
  bool grasped = false;       ///< the gripper closed on something movable
  bool released = false;      ///< it opened at the release height or where the object touched down
  bool touched_down = false;  ///< what it held touched something before the release height
  bool lost_grip = false;     ///< the grip gave way during the carry (a collision pulled too hard)
  int steps = 0;              ///< physics steps used
  Eigen::Vector3d grasp_W = Eigen::Vector3d::Zero();    ///< where the gripper went down (noise)
  Eigen::Vector3d contact_W = Eigen::Vector3d::Zero();  ///< the touched point
  Eigen::Vector3d target_W = Eigen::Vector3d::Zero();   ///< where the contact point was taken
};

/// Executes one pick–turn–(roll)–place step with the gripper: down onto what a ray through the
/// grasp point touches, close, lift to carry height, carry while turning (and rolling) about the
/// contact point, descend towards the place point until the release height or until what it
/// holds touches down, open, and let the world settle. Physics steps throughout: the carried
/// object collides with what it passes, and nothing is put anywhere but by the gripper.
/// Deterministic: bounded by step counts only. Nothing movable under the grasp point:
/// `grasped` false and the world untouched.
ExecutionResult ExecuteAction(Gripper& gripper, const GripperCommand& cmd,
                              const ExecutorOptions& options = {});

/// The world point under a top-view pixel: the surface seen there in `depth` (optical-axis
/// metres), or the table plane where the depth is empty. How a robot turns a plan's pixel
/// into a point.
Eigen::Vector3d PixelToWorld(const Camera& camera, const cv::Mat& depth, double u, double v);

}  // namespace simip::sim
