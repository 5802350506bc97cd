#pragma once

#include "planner/pose_dictionary.h"
#include "sim/render/renderer.h"
#include "sim/spec/asset.h"

namespace simip::loop {

/// Builds the paper's pose dictionary from observations: each object alone on the table in
/// each of its poses, settled in physics and rendered from the top camera at `scale`.
planner::PoseDictionary BuildPoseDictionary(const sim::AssetCatalogue& catalogue,
                                            sim::Renderer& renderer, double scale = 1.0);

}  // namespace simip::loop
