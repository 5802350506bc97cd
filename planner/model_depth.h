#pragma once

#include <opencv2/core.hpp>

#include "core/camera.h"
#include "planner/perception.h"
#include "planner/pose_dictionary.h"

namespace simip::planner {

/// The heights of the compartment box (assets/box_*.json: 70 mm walls and dividers on the
/// table, 5 mm floor slabs), the one prior besides the pose dictionary that DepthFromModels
/// uses.
constexpr double kBoxWallTopM = 0.070, kBoxFloorTopM = 0.005;

/// A depth image (CV_32FC1, metres along the optical axis) for label maps that have none: what
/// an RGB-only perception knows of the scene's 3-D shape. The table is the plane z = 0; the
/// box's place-on pixels are its floor, its other pixels its walls (tops, and faces where the
/// ray meets the floor or table seen around them); every other object is its pose-dictionary
/// model (by name, else by class; the pose the maps give) placed where it best covers its mask,
/// resting on what surrounds it (the table, the box floor, or the object whose hole or place-on
/// surface rings it). Round objects (can, cup, bowl, plate) are surfaces of revolution fitted by
/// their silhouette's centroid and ray-cast; others are rendered (yaw searched for cuboids,
/// position by centroid) and their mask pixels the rendering leaves out ray-cast into the
/// footprint's prism. Mask pixels no model covers get the depth of the surface under them, so
/// the layer builder treats them as background (PerceptionOptions::mask_margin_px). Objects
/// without a dictionary model stay flat at their support. `axes` (optional) receives each
/// fitted model's origin (world xy) by instance id, for LabelMaps::axis; entries of other ids
/// are left as they are. The objects' fits run on up to `threads` threads (each object's fit
/// reads only the label maps); the result does not depend on the count.
cv::Mat DepthFromModels(const LabelMaps& maps, const Camera& camera,
                        const PoseDictionary& dictionary,
                        std::map<int, Eigen::Vector2d>* axes = nullptr, int threads = 1);

}  // namespace simip::planner
