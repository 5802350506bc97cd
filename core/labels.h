#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/io.h"
#include "core/view.h"

namespace simip {

/// Ground truth of one object in a rendered scene (`labels.json` objects[]).
struct ObjectLabel {
  int id = 0;  ///< value in instance.png (1…); the box has an id too
  std::string name;
  std::string asset;  ///< the asset it is an instance of (one asset may appear many times)
  ObjectClass cls = ObjectClass::kNone;
  bool vertical = false;       ///< "lying": horizontal / vertical
  int bbox[4] = {0, 0, 0, 0};  ///< top view visible bbox x, y, w, h (px); zeros if unseen
  int visible_px = 0;          ///< top view
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  bool inside_box = false;
  std::string container;  ///< "box_a/compartment_2", an object name, or "" (on the table)
};

/// A compartment of the box as labelled in part.png.
struct CompartmentLabel {
  int part = 0;      ///< value in part.png
  std::string name;  ///< "box_a/compartment_2"
};

/// What `labels.json` holds.
struct SceneLabels {
  std::vector<ObjectLabel> objects;
  std::vector<CompartmentLabel> compartments;
  std::vector<Camera> cameras;

  const ObjectLabel* FindById(int id) const;
  const ObjectLabel* FindByName(const std::string& name) const;
};

/// A matrix as rows of numbers, and back (throws Json::exception on a malformed value).
Json MatToJson(const Eigen::MatrixXd& m);
Eigen::MatrixXd MatFromJson(const Json& j, int rows, int cols);

Json CameraToJson(const Camera& c);
Camera CameraFromJson(const Json& j);
Json LabelsToJson(const SceneLabels& labels);
/// Throws InputError on a malformed file.
SceneLabels LabelsFromJson(const Json& j, const std::string& file);

}  // namespace simip
