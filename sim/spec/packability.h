#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "sim/spec/asset.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {

/// The judge's independent, geometric packability check ("true shapes, any yaw, >= 1 mm
/// clearance, stacking by inner radius"); it shares no rule with EstimatePackable, the planner
/// or the perspective model. Every object whose `in` chain does not end in a compartment must be
/// put away, as a group: the object on the table and whatever is (transitively) `in` it; a
/// group's footprint is its base object's footprint, in either pose for two-pose cuboids
/// (FootprintHalfExtents(vertical)): a circle of the asset's radius for round assets (tube,
/// cylinder, sphere), a rectangle at any yaw for cuboids. A group goes either (a) into a
/// compartment: alone if its footprint fits with `clearance_m` on every side (circle: diameter
/// + 2c within both sides; rectangle: the exact rectangle-in-rectangle test at any rotation,
/// RectFitsAnyYaw), or side by side with other groups and with the object already in the
/// compartment, if all their footprints, laid axis-aligned along one of the compartment's axes,
/// each with its narrowest extent along that axis among the orientations and poses that fit
/// across (extent + 2c <= width), sum to no more than the length with 2c per footprint; or (b)
/// into a container object (tube: cup, can, bowl) that holds nothing yet and is not part of the
/// group itself, if the base object is round, its FootprintRadius + c <= the container's
/// inner_radius() and its resting height <= the container's height + 1 cm (a cuboid is never
/// stacked); the container's group then carries it, wherever that group goes. A deterministic
/// backtracking search tries the groups largest footprint first (compartments in order, then
/// containers in scene order) and reports the first full assignment. Heights against the box
/// walls and reachability are not checked. An already packed scene is packable with 0 groups.
struct PackabilityResult {
  bool packable = false;
  int groups_outside = 0;  ///< groups that must be put away
  /// The assignment ("red_apple -> in blue_cup; blue_plate -> box_b/compartment_1 ...") when
  /// packable, else the group that found no place or why the scene is invalid.
  std::string why;
};

PackabilityResult CheckPackable(const SceneSpec& scene, const AssetCatalogue& catalogue,
                                double clearance_m = 0.001);

/// Exact test: a size.x × size.y rectangle fits inside a room.x × room.y rectangle (touching
/// allowed) axis-aligned or at some rotation (Carver's condition: p × q, p >= q, fits in a × b,
/// a >= b, iff p <= a and q <= b, or p > a, q <= b and
/// b >= (2pqa + (p² − q²) √(p² + q² − a²)) / (p² + q²)).
bool RectFitsAnyYaw(const Eigen::Vector2d& size, const Eigen::Vector2d& room);
/// The same by trying every `step_deg` in [0°, 90°]; never more permissive than RectFitsAnyYaw.
bool RectFitsAnyYawSampled(const Eigen::Vector2d& size, const Eigen::Vector2d& room,
                           double step_deg = 0.1);
/// CheckPackable's rule for one object alone in a compartment, in the given pose.
bool FitsCompartmentAnyYaw(const AssetDef& object, bool vertical, const Compartment& compartment,
                           double clearance_m = 0.001);
/// CheckPackable's stacking rule (see above).
bool StacksInto(const AssetDef& object, const AssetDef& container, double clearance_m = 0.001);

/// Objects on the table (`x`, `y`), i.e. groups whose `in` chain does not end in a compartment.
int GroupsOutside(const SceneSpec& scene, const AssetCatalogue& catalogue);

/// The paper's Table III: test cases of each plan length 0 … 7 per 240 scenes.
inline constexpr double kPaperPlanLengthCounts[8] = {28.6, 56.2, 34.0, 47.4, 39.2, 19.8, 7.2, 7.6};
/// The target plan length of PaperScene(seed): the normalised Table III histogram's inverse
/// CDF at u = frac((seed + 0.5) · (√5 − 1) / 2), a golden-ratio low-discrepancy sequence, so
/// that any 240 consecutive seeds follow the table to within about one case per bin
/// (independent Rng(seed) draws give 12 and 4 scenes for L = 5 and 6 over seeds 0 … 239, −39 %
/// and −44 %).
int PaperTargetLength(uint64_t seed);

struct PaperSceneInfo {
  int target = 0;          ///< PaperTargetLength(seed)
  int groups_outside = 0;  ///< of the returned scene
  int draws = 0;           ///< RandomScene draws made
  bool exact = false;      ///< groups_outside == target and CheckPackable
  bool packable = false;   ///< CheckPackable of the returned scene
};

/// The bench's scene streams are salted with this, so that no bench scene of any seed is a scene
/// `generate` draws (RandomScene(Derive(Derive(seed, episode), 1))) for any seed: the networks
/// are never benchmarked on their training scenes.
constexpr uint64_t kBenchStreamSalt = 0x62656e63685f7331ull;  // "bench_s1"

/// A scene of the paper's test set: L = PaperTargetLength(seed) groups outside the box and
/// CheckPackable. Draw a (a = 0 … kPaperSceneDraws − 1) uses Rng(sub), sub =
/// Rng::Derive(Rng::Derive(seed, kBenchStreamSalt), a), to pick
/// n = min(8, max(L, 1) + {0, 1, 2}) objects and RandomSceneOptions with p_in_box = 0.8 p and
/// p_stacked = 0.2 p / (1 − 0.8 p), p = (n − L) / n, then RandomScene(Rng::Derive(sub, 1)); the
/// first draw with exactly L groups outside that is packable is returned. If none is, the packable
/// draw with the closest L (ties: the smaller L, then the earlier draw); if no draw is packable at
/// all, draw 0.
SceneSpec PaperScene(uint64_t seed, const AssetCatalogue& catalogue,
                     PaperSceneInfo* info = nullptr);
constexpr int kPaperSceneDraws = 400;

/// RandomScene(Rng::Derive(Rng::Derive(seed, kBenchStreamSalt), a)) for a = 0, 1 … until
/// CheckPackable; after
/// kPackableSceneDraws unpackable draws, the box-only scene RandomScene(seed) with no objects.
SceneSpec RandomPackableScene(uint64_t seed, const AssetCatalogue& catalogue,
                              const std::vector<std::string>& objects = {});
constexpr int kPackableSceneDraws = 200;

}  // namespace simip::sim
