#pragma once

#include <map>
#include <string>
#include <vector>

#include "sim/physics/world.h"

namespace simip::sim {

/// Tolerances of the strict judge. Lengths in metres, angles in degrees.
struct JudgeOptions {
  double max_tilt_deg = 10.0;       ///< upright: the pose's up axis within this of world z
  double wall_tolerance_m = 0.002;  ///< footprint may reach this far past an inner wall
                                    ///< (collision margins are 1 mm)
  double floor_band_m = 0.006;      ///< "bottom on the floor": lowest point at most this high
  double rest_lin_speed = 0.01;     ///< m/s, at rest below
  double rest_ang_speed = 0.2;      ///< rad/s
};

/// Where one object strictly is, and whether it is packed (docs/judge.md).
struct ObjectVerdict {
  int body = -1;  ///< index in State() order
  std::string name, asset;
  /// compartment | container | table | on_rim | on_divider | straddling | on_object | off_table
  std::string kind;
  /// "box_a/compartment_2", a container's name, "table", or "" (kind says what)
  std::string where;
  double tilt_deg = 0;
  bool vertical = false;
  bool expected_vertical = false;
  bool at_rest = true;
  bool in_box_lenient = false;  ///< centre inside the box's inner walls (the old rule)
  bool packed = false;
  /// "" when packed; else the first rule it breaks: off_table | moving | tipped | pose |
  /// on_rim | on_divider | straddling | on_object | not_on_floor | outside | container_not_packed
  std::string why;
};

struct SceneVerdict {
  std::vector<ObjectVerdict> objects;  ///< every object (the box is not judged)
  int packed = 0;
  bool all_packed = false;
  bool nothing_off_table = true;
  bool in_box_lenient = false;  ///< every object's centre inside the box (the old rule)
  double packed_fraction() const {
    return objects.empty() ? 1.0 : static_cast<double>(packed) / objects.size();
  }
  const ObjectVerdict* Find(int body) const;
};

/// Judges the physical state strictly: every object at rest in a compartment — its whole
/// footprint within the compartment's inner walls, its bottom on the floor, not on a divider
/// or rim — or inside a container (cup, can, bowl) that is itself packed; upright (tilt ≤
/// max_tilt_deg) and lying/standing as `expected_vertical` says (by body index; bodies not in
/// the map may take either pose); nothing off the table. Needs only the states' assets,
/// poses and speeds, so a recorded final state can be re-judged.
SceneVerdict JudgeScene(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                        const std::map<int, bool>& expected_vertical = {},
                        const JudgeOptions& options = {});

/// What lies under the world point (x, y) in physics, as the judge names places: a
/// compartment ("box_a/compartment_2", kind compartment), a container's opening (its name,
/// kind container), "table", or on_rim / on_divider / on_object. Bodies in `ignore` (the
/// object being placed and what it carries) are looked through.
struct PlaceUnder {
  std::string kind, where;
  int body = -1;
};
PlaceUnder PlaceUnderPoint(const World& world, double x, double y,
                           const std::vector<int>& ignore = {});

/// Recomputes containment and speeds-derived fields from recorded poses: builds BodyStates
/// (box first) from name/asset/pose records, as run.json's final_state holds them.
std::vector<BodyState> StatesFromRecord(std::vector<BodyState> states,
                                        const AssetCatalogue& catalogue);

}  // namespace simip::sim
