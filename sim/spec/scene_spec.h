#pragma once

#include <cstdint>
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
};

/// What a scene *is*: immutable, parsed and validated from `simip-scene/1` JSON.
struct SceneSpec {
  std::string file;
  BoxSpec box;
  std::vector<ObjectSpec> objects;  ///< file order
  ExpectSpec expect;
  bool has_expect = false;

  const ObjectSpec* FindObject(const std::string& name) const;
  /// Objects ordered so that every `in` target comes before the object placed in it.
  std::vector<const ObjectSpec*> PlacementOrder() const;
};

/// Parses and validates a scene. Every problem is collected and thrown as one InputError with
/// `file:line: field: what` lines (unknown keys, unknown assets, duplicate names or assets,
/// overlapping objects, objects off the table, out-of-range numbers, bad `in` targets,
/// containers too small).
SceneSpec ParseScene(const std::string& text, const std::string& file,
                     const AssetCatalogue& catalogue);
/// Reads a scene file; missing / unreadable / empty / malformed files are told apart.
SceneSpec LoadScene(const std::string& path, const AssetCatalogue& catalogue);
/// The scene as `simip-scene/1` JSON (ParseScene of its dump gives the same spec).
Json SceneToJson(const SceneSpec& scene);

/// Table extent that objects must lie within (half sizes, metres).
constexpr double kTableHalfX = 0.5;
constexpr double kTableHalfY = 0.375;

struct RandomSceneOptions {
  int min_objects = 1;
  int max_objects = 9;          ///< of the 8 object assets (all 8 may be drawn)
  double p_in_box = 0.25;       ///< chance that a drawn object starts in a compartment
  double p_stacked = 0.1;       ///< chance that a drawn object starts inside a container
  double p_vertical = 0.3;      ///< chance that a two-pose object starts vertical
  std::string box_asset;        ///< empty = random box
};

/// A scene drawn the way the paper collected its data: a box and a random subset of the
/// objects at random non-overlapping poses on the table, some possibly already in the box or
/// stacked. Deterministic in `seed`; always passes ParseScene validation.
SceneSpec RandomScene(uint64_t seed, const AssetCatalogue& catalogue,
                      const RandomSceneOptions& options = {});

}  // namespace simip::sim
