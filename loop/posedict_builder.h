#pragma once

#include <string>
#include <vector>

#include "planner/pose_dictionary.h"
#include "sim/render/renderer.h"
#include "sim/spec/asset.h"

namespace simip::loop {

/// Builds the paper's pose dictionary from observations: each object alone on the table in
/// each of its poses, settled in physics and rendered from the top camera at `scale`. With
/// `names`, only those assets; else every object asset of the catalogue.
planner::PoseDictionary BuildPoseDictionary(const sim::AssetCatalogue& catalogue,
                                            sim::Renderer& renderer, double scale = 1.0,
                                            const std::vector<std::string>& names = {});

/// The pose dictionary entries of one user asset (`AssetDef::user`), from the cache under
/// PosedictCacheDir() keyed by the asset's content (its file, mesh, materials and textures)
/// and simip's version, or built by BuildPoseDictionary and cached. `*built` tells which.
planner::PoseDictionary UserAssetEntries(const sim::AssetCatalogue& catalogue,
                                         const std::string& asset, sim::Renderer& renderer,
                                         bool* built = nullptr);

/// `dict` with the entries of every user asset in `assets` that it lacks (UserAssetEntries):
/// the dictionary a scene of the user's objects is planned with.
planner::PoseDictionary WithUserAssetEntries(const planner::PoseDictionary& dict,
                                             const sim::AssetCatalogue& catalogue,
                                             const std::vector<std::string>& assets,
                                             sim::Renderer& renderer);

/// $SIMIP_CACHE/posedict, else $XDG_CACHE_HOME/simip/posedict, else ~/.cache/simip/posedict.
std::string PosedictCacheDir();

}  // namespace simip::loop
