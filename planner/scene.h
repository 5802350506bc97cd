#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/labels.h"
#include "core/view.h"

namespace simip::planner {

/// Top-view appearance of one object in one pose, object centred; all four patches have the
/// same size and the rotation pivot is the patch centre ((w-1)/2, (h-1)/2).
struct Appearance {
  cv::Mat rgb;         ///< CV_8UC3 BGR, black outside the mask
  cv::Mat mask;        ///< CV_8UC1, 255 on the object
  cv::Mat affordance;  ///< CV_8UC1 AffordanceBit mask
  cv::Mat depth;       ///< CV_32FC1, metres along the top camera's optical axis

  bool empty() const { return mask.empty(); }
};

/// Rotates an appearance by `angle_deg` counter-clockwise as seen in the image (= about world
/// +z seen from above for the top camera), nearest neighbour for mask/affordance, bilinear for
/// RGB/depth, and crops it to the tight bounding box of the rotated mask. `pivot` receives the
/// position of the rotation pivot inside the returned patch.
Appearance RotateAppearance(const Appearance& a, double angle_deg, cv::Point2d* pivot);

/// The box of `size` whose centre ((w-1)/2, (h-1)/2) is at `centre`, rounded to pixels.
cv::Rect PlacedBox(cv::Size size, cv::Point2d centre);

/// One object of a parsed or imagined scene, as a layer over the background.
struct Layer {
  int id = 0;  ///< instance id of the perceived object
  std::string name;
  ObjectClass cls = ObjectClass::kNone;
  bool vertical = false;  ///< pose: lying horizontal or standing vertical

  Appearance base;         ///< appearance before `angle_deg` is applied
  double angle_deg = 0.0;  ///< rotation of `base`, CCW in the image
  cv::Point2d pivot;       ///< image position of the base patch centre (the rotation pivot)

  // Rendered state, kept in sync with base/angle/pivot by Update().
  cv::Rect bbox;         ///< tight bounding box of `mask` in the image, px
  Appearance rendered;   ///< bbox-sized patches (mask/rgb/affordance/depth)
  cv::Point2d centroid;  ///< mask centroid in the image, px

  int parent = 0;             ///< id of the layer this one rests in/on (0 = none)
  std::vector<int> children;  ///< ids, bottom to top
  bool inside_box = false;    ///< centroid inside the box region (derived from images)

  /// Recomputes the rendered patches and bbox from base/angle/pivot.
  void Update();
};

/// A scene split into a background and object layers (the paper's parsed scene). The same type
/// holds perceived and imagined scenes.
struct ParsedScene {
  Camera camera;
  cv::Mat background;             ///< CV_8UC3, the scene without its movable objects
  cv::Mat background_affordance;  ///< CV_8UC1, what is under the objects (box, table)
  cv::Mat background_part;        ///< CV_8UC1 compartment numbers
  cv::Mat background_depth;       ///< CV_32FC1
  cv::Mat box_region;             ///< CV_8UC1, filled convex hull of the box-class pixels
  int box_id = 0;
  std::string box_name;
  std::vector<CompartmentLabel> compartments;  ///< part number → name

  std::vector<Layer> layers;
  std::vector<int> root_order;  ///< ids of top-level layers, bottom to top

  cv::Mat affordance;  ///< composited affordance map (Recompose())
  cv::Mat part;        ///< composited compartment map (Recompose())

  int width() const { return background.cols; }
  int height() const { return background.rows; }
  const Layer* Find(int id) const;
  Layer* Find(int id);
  /// Ids in drawing order: each root, then its children recursively (above their parent).
  std::vector<int> DrawOrder() const;
  /// `id` and all layers resting in/on it.
  std::vector<int> Subtree(int id) const;
  /// Composites into the image region `roi`, leaving out the layers in `exclude`. Any output
  /// pointer may be null; outputs are roi-sized. `instance` is CV_16U layer ids (0 = none).
  void ComposeRoi(cv::Rect roi, const std::vector<int>& exclude, cv::Mat* rgb, cv::Mat* aff,
                  cv::Mat* part_out, cv::Mat* instance, cv::Mat* depth) const;
  cv::Mat ComposeRgb() const;
  cv::Mat ComposeInstance() const;
  /// Re-segments the imagined scene: composited affordance and compartment maps.
  void Recompose();
  /// Moves `id` and its subtree rigidly: rotate by `delta_deg` about the layer's bbox centre,
  /// then translate so that the bbox centre lands on `to`.
  void MoveSubtree(int id, double delta_deg, cv::Point2d to);
  /// Re-parents `id` under `parent` (0 = top level, drawn above all other roots).
  void SetParent(int id, int parent);
  bool InBox(cv::Point2d p) const;
  /// Updates `inside_box` of every layer.
  void UpdateInsideBox();
  /// Top-level layers whose centroid is outside the box region, sorted by id.
  std::vector<int> OutsideObjects() const;
  /// Name of a compartment number ("" if unknown).
  std::string CompartmentName(int part_number) const;
};

/// Fills the pixels of `img` (1 channel, any depth) where `hole` is non-zero with the value of
/// the nearest pixel outside the hole. No-op when there is no such pixel.
void FillNearest(cv::Mat& img, const cv::Mat& hole);
/// Same for several images of the hole's size (one distance transform).
void FillNearest(const std::vector<cv::Mat*>& images, const cv::Mat& hole);

}  // namespace simip::planner
