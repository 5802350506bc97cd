#pragma once

#include <Eigen/Geometry>
#include <vector>

#include "sim/assets/mesh_model.h"

namespace simip::sim {

/// One way an object comes to rest on a flat table.
struct RestPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< of O in the world, yaw removed
  double tilt_deg =
      0;  ///< between the file's up and world up (0 upright, 90 lying, 180 upside down)
  double height_m = 0;  ///< of the object resting so
  double fraction = 0;  ///< of the drops that ended here
};

/// Drops the object's convex parts (uniform density) from 48 orientations onto a plane in a
/// Bullet world of its own, lets each settle (counted steps, at most 1200 at 240 Hz) and
/// clusters the rest poses by tilt (15°) and height (4 mm); most frequent first. Cached by the
/// mesh's content hash next to its convex parts.
std::vector<RestPose> FindRestPoses(const MeshModel& mesh);

}  // namespace simip::sim
