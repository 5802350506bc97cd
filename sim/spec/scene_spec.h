#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "sim/spec/asset.h"

namespace simip::sim {

/// One object line of a scene file. Either `x`,`y` on the table or `in` another object or a
/// box compartment (`box_a/compartment_2`).
struct ObjectSpec {
  std::string name;
  std::string asset;
  int line = 0;
  bool placed_xy = true;  ///< false when `in` is used
  double x = 0, y = 0;    ///< metres
  double yaw_deg = 0;
  bool vertical = false;  ///< `lying`: "horizontal" (default) or "vertical"
  std::string in;         ///< target object name or "<box>/<compartment>"; empty if none
};

struct BoxSpec {
  std::string asset;
  int line = 0;
  double x = 0, y = 0, yaw_deg = 0;
};

/// The optional `expect` block, used by scenario tests and `simip run`.
struct ExpectSpec {
  std::optional<std::string> plan_status;  ///< solved | already_packed | no_valid_action | timeout
  std::optional<int> max_steps;
  std::optional<int> min_steps;
  std::optional<bool> executed_success;
  /// The run is known to fail this way (a failure class such as "physics:tipped", or its
  /// prefix "physics"): the expectation holds while it fails so, and fails loudly once it
  /// passes or fails otherwise.
  std::optional<std::string> known_failure;
  /// At least this many objects packed (strict judge), and/or these objects packed.
  std::optional<int> objects_packed_min;
  std::vector<std::string> objects_packed_names;
  /// Final placements, judged from physics: object name → "in <compartment or container>",
  /// "on table" or "upright".
  std::vector<std::pair<std::string, std::string>> placements;
  /// Plan time budget (ms); reported always, judged only with --enforce-time.
  std::optional<double> max_plan_ms;
  /// Per-method blocks: their keys replace the ones above for that method.
  std::map<std::string, ExpectSpec> methods;

  /// The expectations for `method`: this block with the method's block laid over it.
  ExpectSpec For(const std::string& method) const;
};

/// What a scene *is*: immutable, parsed and validated from `simip-scene/1` JSON.
/// The asset folders a scene file names (`"assets"`), resolved against its folder; empty when
/// it names none or cannot be read (the scene loader reports that).
std::vector<std::string> SceneAssetDirs(const std::string& scene_path);

struct SceneSpec {
  std::string file;
  std::string description;  ///< optional free text (`"description"`)
  /// `"assets"`: folders of the user's assets the scene needs, relative to the scene file, as
  /// written (the commands add them beside the bundled assets; SceneAssetDirs).
  std::vector<std::string> assets;
  BoxSpec box;
  std::vector<ObjectSpec> objects;  ///< file order
  ExpectSpec expect;
  bool has_expect = false;

  const ObjectSpec* FindObject(const std::string& name) const;
  /// Objects ordered so that every `in` target comes before the object placed in it.
  std::vector<const ObjectSpec*> PlacementOrder() const;
};

/// Parses and validates a scene (docs/scenes.md). Every problem is collected and thrown as one
/// InputError with `file:line: field: what` lines, field like `objects[2].in` or `box.yaw_deg`:
///  - unknown keys at any level; missing `format`/`box`/`objects`; wrong types; numbers out of
///    range (|x|, |y| <= 10 m, yaw_deg in [-3600, 3600]); names and descriptions not UTF-8;
///  - unknown assets, a box asset as an object or an object asset as the box; duplicate names;
///    the same asset twice; `lying: vertical` for an asset without a vertical pose;
///  - an object needs either `x` and `y` or `in` (never both); `yaw_deg` is allowed with `in`;
///  - footprints (circles for round assets, rotated rectangles for cuboids and the box) of the
///    box and of every object at x, y must lie on the table (kTableHalfX/Y) and be kClearance
///    apart;
///  - `in` "<box>/<compartment>": the scene's box, an existing compartment, and the object's
///    footprint in its pose fits at yaw 0 or 90 in the box frame (FitsInCompartment);
///    `in` "<object>": an existing other object that is a container it fits (FitsInContainer),
///    no cycles; at most one object directly in each compartment and in each container.
/// A malformed document (ParseJson) is reported as `file:line: json: what`.
SceneSpec ParseScene(const std::string& text, const std::string& file,
                     const AssetCatalogue& catalogue);
/// Reads a scene file; missing / unreadable / empty / malformed files are told apart.
SceneSpec LoadScene(const std::string& path, const AssetCatalogue& catalogue);
/// The scene as `simip-scene/1` JSON (ParseScene of its dump gives the same spec).
Json SceneToJson(const SceneSpec& scene);

/// Table extent that objects must lie within (half sizes, metres).
constexpr double kTableHalfX = 0.5;
constexpr double kTableHalfY = 0.375;
/// Smallest gap between footprints on the table, and between an object and the walls of the
/// compartment or container it is `in` (metres, per side).
constexpr double kClearance = 0.002;

/// The outline of an object or box on the table seen from above: a circle (round assets) or a
/// rectangle rotated by `yaw_rad` about its centre (cuboids and boxes), world frame, metres.
struct Footprint {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  bool round = false;
  double radius = 0;                               ///< round only
  Eigen::Vector2d half = Eigen::Vector2d::Zero();  ///< rectangle half extents
  double yaw_rad = 0;                              ///< rectangle only
  /// Half extents of the axis-aligned box that holds the footprint.
  Eigen::Vector2d AabbHalf() const;
};
/// Footprint of `asset` at (x, y) with the given yaw and pose.
Footprint FootprintOf(const AssetDef& asset, double x, double y, double yaw_deg, bool vertical);
/// True if the two footprints are at least `clearance` apart (exact for circles, separating
/// axis test for rectangles, so never more permissive than the true distance).
bool FootprintsClear(const Footprint& a, const Footprint& b, double clearance);
/// True if the footprint lies within |x| <= kTableHalfX and |y| <= kTableHalfY.
bool FootprintOnTable(const Footprint& f);
/// True if the object's footprint in the given pose, at yaw 0 or 90 in the box frame, fits in
/// the compartment with `clearance` on every side. With `object_scale` and
/// `compartment_scale` ≠ 1 it compares apparent (image) sizes instead.
bool FitsInCompartment(const AssetDef& object, bool vertical, const Compartment& compartment,
                       double clearance = kClearance, double object_scale = 1.0,
                       double compartment_scale = 1.0);
/// The rule ParseScene applies to `in` an object: the target is a container and its inner
/// radius exceeds the object's FootprintRadius + kClearance.
bool FitsInContainer(const AssetDef& object, bool vertical, const AssetDef& container);
/// The stricter rule random scenes and EstimatePackable use for stacking: FitsInContainer, the
/// object is round (apple, cup, can …, not a cuboid) and it is no taller than the container
/// plus 1 cm (an apple in a cup or the bowl, a cup in the can; not the can in the bowl).
bool CanStack(const AssetDef& object, const AssetDef& container);

struct RandomSceneOptions {
  int min_objects = 1;
  int max_objects = 9;      ///< of the 8 object assets (all 8 may be drawn)
  double p_in_box = 0.25;   ///< chance that a drawn object starts in a compartment
  double p_stacked = 0.1;   ///< chance that a drawn object starts inside a container
  double p_vertical = 0.3;  ///< chance that a two-pose object starts vertical
  std::string box_asset;    ///< empty = random box
  /// The objects to draw from, one entry per instance (ParseObjectList): all of them go on the
  /// table, a repeated asset under the names asset_1, asset_2, … Empty: a random subset of the
  /// bundled objects (never the user's, so the scene sets stay the paper's).
  std::vector<std::string> objects;
};

/// `--objects jar*3,mug,red_apple`: asset names with counts, expanded in order. Throws
/// InputError ("--objects", what) on an unknown asset, a box, or a bad count.
std::vector<std::string> ParseObjectList(const std::string& list, const AssetCatalogue& catalogue);

/// A scene drawn the way the paper collected its data: a box and a random subset of the
/// objects at random non-overlapping poses on the table, some possibly already in the box or
/// stacked. Deterministic in `seed`; always passes ParseScene validation.
SceneSpec RandomScene(uint64_t seed, const AssetCatalogue& catalogue,
                      const RandomSceneOptions& options = {});

/// Clearance per side the packing estimate leaves, as the planner's 3-D validity does (its
/// footprint clearance plus a millimetre), metres.
constexpr double kPlannerClearance = 0.004;
/// Top camera height used by EstimatePackable's perspective rule (docs/outputs.md), metres.
constexpr double kEstimateCameraHeight = 1.0;
/// Apparent magnification of a compartment in the top view (its rim is about 7 cm up).
constexpr double kEstimateCompartmentScale = 1.075;

/// A quick, image-free estimate of whether the scene can be fully packed. Every object whose
/// `in` chain does not end in a compartment must be put away; an object carries whatever is
/// (transitively) inside it. A backtracking search assigns each such group either
///  - to a free compartment (no object directly in it) where it fits: the group's footprint
///    at yaw 0 or 90 in the box frame, in either pose for two-pose objects, scaled by the
///    perspective magnification 1 / (1 − h) (h = the group's height above its base, camera at
///    kEstimateCameraHeight), with kClearance per side, must fit inside the compartment
///    scaled by kEstimateCompartmentScale — the sizes the planner sees in the top image; or
///  - into a free container (nothing directly in it, in the box or not, not part of the
///    group itself) by CanStack; the container's group then carries it.
/// Returns true if every group finds a place (true for an already packed scene).
bool EstimatePackable(const SceneSpec& scene, const AssetCatalogue& catalogue);

}  // namespace simip::sim
