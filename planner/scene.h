#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/camera.h"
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

/// Perspective-aware imagination: the visible surface of an object as 3-D points, recovered
/// from the depth image and the top camera model. An imagined move re-projects the points
/// through the camera at the new pose instead of shifting pixels, so a tall object seen far from
/// the image centre shows the side it would really show there. The silhouette is the convex
/// hull of the projected points and, for prismatic objects (vertical walls: cups, can, bowl,
/// plate, cuboids), of the same points dropped onto the support; the apple is not extruded.
struct SurfaceModel {
  Camera camera;                 ///< the camera the points were seen with
  std::vector<cv::Point3f> p_O;  ///< object frame: origin on the support under the top centre
  std::vector<cv::Vec3b> rgb;
  std::vector<uchar> aff;
  float height = 0;  ///< top above the support, m
  bool extrude = true;
  uchar side_aff = 0;                    ///< affordance of surfaces seen only after a move (walls)
  std::vector<cv::Point2f> footprint_O;  ///< convex hull of the points' xy, object frame, m
  float hole_floor = -1;  ///< containers: height of the lowest visible hole point, else −1

  /// From an appearance patch whose top-left is `tl` in the image of `camera`; `support_z` is the
  /// height of the surface the object rests on. The origin goes under the centre of the top
  /// surface, or under `axis` (world xy) when the perception fitted a model and knows it. Null
  /// when the patch has too little depth.
  static std::shared_ptr<const SurfaceModel> FromPatch(const Appearance& a, cv::Point tl,
                                                       const Camera& camera, double support_z,
                                                       ObjectClass cls, Eigen::Vector3d* origin_W,
                                                       const Eigen::Vector2d* axis = nullptr);
  /// Renders the object with its frame at `origin_W` turned by `yaw_rad` (CCW from above):
  /// bbox-sized patches; `bbox` receives the image box.
  Appearance Render(const Eigen::Vector3d& origin_W, double yaw_rad, cv::Rect* bbox) const;
  /// Image box of the object at a pose (footprint at the support and at the top, or at
  /// `column_m` above the support when given), px.
  cv::Rect ImageBox(const Eigen::Vector3d& origin_W, double yaw_rad, double column_m = -1) const;
  /// The footprint polygon in world xy at a pose.
  std::vector<cv::Point2f> FootprintW(const Eigen::Vector3d& origin_W, double yaw_rad) const;
};

/// Where a model's origin (the centre of its footprint on its support) goes for target pixel
/// `to`: the surface point seen there, with optical-axis depth `surface_depth` (0: the table
/// plane). The executor maps the plan's `place_px` the same way.
Eigen::Vector3d OriginForTarget(const Camera& camera, cv::Point2d to, double surface_depth);

/// One object of a parsed or imagined scene, as a layer over the background.
struct Layer {
  int id = 0;  ///< instance id of the perceived object
  std::string name;
  std::string asset;  ///< what the pose dictionary knows it as (empty: its name)
  const std::string& dictionary_key() const { return asset.empty() ? name : asset; }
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

  /// 3-D model (may be null: then the layer moves as a flat patch, as in the paper).
  std::shared_ptr<const SurfaceModel> model;
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();  ///< model frame origin in the world
  double yaw_rad = 0.0;                                ///< model rotation, CCW from above

  /// Recomputes the rendered patches and bbox: from the model when there is one, else from
  /// base/angle/pivot.
  void Update();
  /// It has a hole (cup, can, bowl): things may be put into it.
  bool IsContainer() const;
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
  std::map<int, std::string> compartments;  ///< part number → name (may be empty)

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
  /// Objects not packed in imagination, sorted by id: top-level layers whose centroid is
  /// outside the box region, and layers resting on a layer that is not a container.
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
