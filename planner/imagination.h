#pragma once

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "planner/pose_dictionary.h"
#include "planner/scene.h"

namespace simip::planner {

struct ValidityOptions {
  /// Conflict area threshold at 1024×768 (paper: 30 px); an action is valid if conflict < it.
  int conflict_threshold_px = 30;
  /// Scale the threshold by (width/1024)².
  bool scale_with_resolution = true;
  /// Perspective-aware check only: the object's footprint is grown by this much before the
  /// conflict is counted, so that a placement that is valid leaves room for a real gripper's
  /// error instead of touching the wall. Metres.
  double clearance_m = 0.003;
  /// Room the search prefers (PlannerOptions::least_conflict): among valid placements, one whose
  /// footprint grown by this much touches nothing goes first, so that a few millimetres of
  /// perception error do not put an object on a wall, a rim or its neighbour. Metres; 0: off.
  double room_m = 0.008;

  int ThresholdFor(int image_width) const;
};

/// One imagined pick & place, optionally rotated (CCW in the image, degrees, relative to the
/// object's current orientation, or to the dictionary pose when flipped) and flipped.
struct Action {
  int object_id = 0;
  int rotate_deg = 0;
  bool flip = false;
  cv::Point target_px;  ///< where the bbox centre of the object lands
};

/// Why an action is invalid (kValid when it is not).
enum class Verdict { kValid, kOutsideImage, kNotOnPlace, kConflict, kOutsideBox, kCannotFlip };
const char* VerdictName(Verdict v);

struct ActionCheck {
  Verdict verdict = Verdict::kValid;
  bool valid() const { return verdict == Verdict::kValid; }
  int conflict_px = 0;   ///< may stop counting at the threshold unless exact
  int target_layer = 0;  ///< layer under the target pixel (the new parent), 0 = background
  int target_part = 0;   ///< compartment number under the target pixel, 0 = none
  bool into_hole = false;
  cv::Rect placed_bbox;  ///< the object's bbox after the action, px
  /// Conflict pixels of the footprint grown by ValidityOptions::room_m (Imagination::Room);
  /// -1: not counted.
  int room_px = -1;
};

/// A connected place-on or hole region of one owner (a compartment or an object), with
/// candidate target pixels: the most free point (distance-transform maximum) first, then
/// jittered points at least half as free.
struct PlaceRegion {
  int owner_layer = 0;  ///< 0 = background (a compartment)
  int part = 0;
  bool hole = false;
  int area_px = 0;
  double inscribed_px = 0;  ///< radius of the largest free disc
  cv::Rect bbox;
  std::vector<cv::Point> points;
};

/// Rotated appearances keyed by (source pixels, angle); layers share their base pixels across
/// imagined scenes, so one cache serves a whole search.
class PoseCache {
 public:
  const Appearance& Get(const Appearance& base, double angle_deg);

 private:
  std::map<std::pair<const void*, long>, Appearance> poses_;
};

/// Imagines actions on one scene: checks them against the paper's validity rules and applies
/// them. Caches rotated poses and per-object maps, so one instance serves one search step.
class Imagination {
 public:
  /// `scene` must outlive this object.
  Imagination(const ParsedScene& scene, const PoseDictionary* dictionary, ValidityOptions options,
              uint64_t seed, int jitter_points = 4, PoseCache* cache = nullptr);

  const ParsedScene& scene() const { return scene_; }
  int threshold_px() const { return threshold_; }
  /// Whether `id` has a dictionary entry for its other pose (and carries nothing).
  bool CanFlip(int id) const;
  /// The object's mask/appearance after rotating by `rotate_deg` (and flipping).
  const Appearance& Pose(int id, bool flip, int rotate_deg);
  /// Paper's validity: on place-on/hole, inside the image, conflict with `obstruct` of the scene
  /// without the object (and what it carries) below threshold, in the box afterwards unless
  /// put into a hole. With `exact` the conflict count does not stop at the threshold.
  ActionCheck Check(const Action& a, bool exact = false);
  /// Conflict pixels (up to the threshold) of a valid action's footprint grown by
  /// ValidityOptions::room_m; 0 when that is off, and for flat layers their conflict count.
  int Room(const Action& a, const ActionCheck& c);
  /// The imagined scene after the action (re-segmented: affordance map recomposed). The action
  /// is applied whatever its validity.
  ParsedScene Apply(const Action& a) const;
  /// Regions the object `id` could be placed on (its own subtree left out), sorted by owner.
  std::vector<PlaceRegion> RegionsFor(int id);
  /// The affordance map without `id` and its subtree.
  const cv::Mat& AffordanceWithout(int id);
  /// Depth (m) at a pixel of the scene without `id`'s subtree.
  double DepthWithout(int id, cv::Point p) const;
  /// The layer seen at a pixel of the scene without `id`'s subtree (0: the background).
  int InstanceWithout(int id, cv::Point p) const;
  /// The model an action moves, where its origin goes and its yaw (`c`: the target found by
  /// Check); null for a flat layer.
  const SurfaceModel* Placed(const Action& a, const ActionCheck& c, Eigen::Vector3d* origin,
                             double* yaw) const;

 private:
  int CountConflict3D(const SurfaceModel& model, const Eigen::Vector3d& origin, double yaw,
                      cv::Rect roi, int id, const cv::Mat& aff, int limit,
                      double clearance_m) const;
  void BuildRegions();
  void BuildRegionsIn(cv::Rect roi);
  /// The scene without one object's subtree over `roi`, the subtree's bounding box: outside it
  /// the scene without the subtree is the whole scene (ComposeRoi composites pixel by pixel).
  struct Without {
    cv::Rect roi;
    cv::Mat affordance, depth, instance;
  };
  const Without& WithoutMaps(int id) const;
  /// The whole scene's composited depth and instance maps, made on first use.
  void ComposeWhole() const;
  /// Depth of the scene without `id`'s subtree over `roi` (inside the image): a fresh buffer.
  cv::Mat DepthWithoutRoi(int id, cv::Rect roi) const;

  const ParsedScene& scene_;
  const PoseDictionary* dictionary_;
  ValidityOptions options_;
  int threshold_;
  uint64_t seed_;
  int jitter_points_;
  PoseCache own_cache_;
  PoseCache* cache_;
  std::map<int, cv::Mat> aff_without_;
  // Lazily filled caches of pure functions of the scene (const queries fill them).
  mutable std::map<int, Without> without_;
  mutable cv::Mat whole_depth_, whole_instance_;
  bool regions_built_ = false;
  std::vector<PlaceRegion> regions_;
};

/// Number of conflict pixels: mask pixels (patch placed with its top-left at `tl`) on which
/// `aff` has the obstruct bit. Stops once the count exceeds `limit` (< 0: never).
int CountConflict(const cv::Mat& mask, cv::Point tl, const cv::Mat& aff, int limit);

}  // namespace simip::planner
