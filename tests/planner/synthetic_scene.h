#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/labels.h"
#include "core/view.h"

namespace simip::planner::testing {

/// Shapes drawn with OpenCV, at 1024×768 pixel units (scaled with the resolution).
enum class Shape { kDisc, kContainer, kPlate, kRect };

struct SynthObject {
  std::string name;
  ObjectClass cls = ObjectClass::kApple;
  Shape shape = Shape::kDisc;
  cv::Point2d centre;      ///< px at 1024×768
  double radius = 30;      ///< discs, containers (outer), plates
  double hole_radius = 0;  ///< containers
  cv::Size2d size;         ///< rects
  double angle_deg = 0;    ///< rects
  bool vertical = false;
  cv::Scalar color = cv::Scalar(0, 0, 200);
  double height_m = 0.05;
};

struct SynthScene {
  int width = 1024, height = 768;
  bool with_box = true;
  cv::Rect box_outer = cv::Rect(80, 120, 420, 360);  ///< at 1024×768
  std::vector<cv::Rect> floors;                      ///< compartment floors, part = index + 1
  std::vector<SynthObject> objects;                  ///< drawn in order (later on top)
};

/// A box with five compartments of different sizes (the default test layout).
SynthScene DefaultBoxScene();
/// Renders the scene: RGB, depth, instance (box id 1, objects 2…), class, affordance, part,
/// amodal; `labels` receives names/classes/poses and compartments.
View RenderSynthetic(const SynthScene& scene, SceneLabels* labels);

}  // namespace simip::planner::testing
