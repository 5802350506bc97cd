#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/view.h"

namespace simip::planner::learned {

/// One annotated object of a dataset image (a `simip generate` COCO annotation).
struct DatasetObject {
  int object_id = 0;  ///< value in the instance image
  ObjectClass cls = ObjectClass::kNone;
  cv::Rect bbox;  ///< visible bbox, px
  bool vertical = false;
  std::string name;
  /// With `simip generate --occluder-free`, for objects others hide part of: the amodal mask
  /// and the top view without the other objects (absolute paths; else empty).
  std::string amodal, occluder_free;
};

/// One image of a `simip generate` dataset with the paths of its label images.
struct DatasetImage {
  int image_id = 0;
  std::string split;
  std::string rgb, instance, class_id, affordance, depth;  ///< absolute paths
  /// With `--cameras all`: the IPM top view and each side view warped alone (else empty).
  std::string ipm_rgb;
  std::vector<std::string> ipm_sides;
  Camera camera;
  std::vector<DatasetObject> objects;
};

/// The images of `dir/annotations.json` whose split is `split` (all when empty), in file order.
/// Throws InputError (`<dir>/annotations.json: …`) when the file is missing or malformed.
std::vector<DatasetImage> LoadDataset(const std::string& dir, const std::string& split);

/// Reads a PNG with IMREAD_UNCHANGED; throws InputError naming the file when it cannot.
cv::Mat ReadImage(const std::string& path, int expected_type);

}  // namespace simip::planner::learned
