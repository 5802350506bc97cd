#pragma once

#include <string>
#include <vector>

#include "core/rng.h"
#include "sim/spec/asset.h"
#include "sim/spec/scene_spec.h"

namespace simip::sim {

/// The class of objects that are not part of the task: labelled like any object (instance,
/// class, depth, amodal), never packed by the planner, never judged.
inline constexpr const char* kDistractorClass = "distractor";

/// The procedural distractor shapes `distractor_00` … `distractor_23`: blocks, cylinders and
/// discs of 2–9 cm in random colours, class `distractor`. Made from numbers, the same every
/// time.
std::vector<AssetDef> ProceduralDistractors();

/// The assets distractors are drawn from: the procedural ones (added to `catalogue` if it
/// lacks them) and every asset of the catalogue whose class is `distractor` (a user's own).
std::vector<std::string> DistractorPool(AssetCatalogue& catalogue);
/// The catalogue's assets of class `distractor`, sorted.
std::vector<std::string> DistractorNames(const AssetCatalogue& catalogue);

/// Adds `count` distractors drawn from `pool` to `scene`, each on the table at a spot clear of
/// the box and of every other object by 2 cm (so between the task's objects as clutter, or
/// beside them), named `distractor_1` …; fewer when the table has no room.
void AddDistractors(SceneSpec& scene, const AssetCatalogue& catalogue,
                    const std::vector<std::string>& pool, int count, Rng& rng);

}  // namespace simip::sim
