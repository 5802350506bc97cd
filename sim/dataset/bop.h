#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/io.h"
#include "core/labels.h"
#include "core/view.h"
#include "sim/spec/asset.h"

namespace simip::sim {

// BOP output (`simip generate --format bop`): the layout of bop_toolkit's
// docs/bop_datasets_format.md under `bop/`, JSON as its inout.save_json writes it. Lengths are
// mm. One BOP scene per episode (scene id = episode index); image id = the capture's step in
// the episode × the number of cameras + the camera (top 0, side0…3 1…4).

/// Depth PNGs (uint16) are in units of this many mm: 0.1 mm steps up to 6.55 m.
inline constexpr double kBopDepthScale = 0.1;

/// A file to write: dataset-relative path and bytes.
using BopFile = std::pair<std::string, std::string>;

/// obj_id of every asset of the catalogue: 1 + its place among the names (sorted).
std::map<std::string, int> BopObjectIds(const AssetCatalogue& catalogue);

/// Writes `out/bop/models/`, each file atomically: `obj_XXXXXX.ply` per asset (the rendered
/// mesh, BuildAssetMesh, in the asset's object frame, mm; binary little-endian with normals
/// and colours), `models_info.json` (diameter and bounding box, mm) and, last,
/// `obj_names.json` (obj_id → asset name).
void WriteBopModels(const std::string& out, const AssetCatalogue& catalogue);

/// The files of `bop/` besides the scenes, for MergeDataset: the models WriteBopModels wrote into
/// each of `dirs` (read from the first; throws InputError if they are missing or the shards'
/// obj_names.json differ) and `bop/camera.json` with the intrinsics of `top`.
std::vector<BopFile> BopDatasetFiles(const std::vector<std::string>& dirs, const Camera& top);

/// One view in BOP form: its images and its entry for the scene's JSON files.
struct BopView {
  std::vector<std::pair<std::string, cv::Mat>> pngs;  ///< dataset-relative path, image
  Json entry;  ///< {"im_id", "scene_camera", "scene_gt", "scene_gt_info"}
};

/// `rgb/`, `depth/` (from `depth_m`, the view's depth in metres as written, noise included),
/// and per GT `mask/` (its amodal mask; its visible one where the renderer made none) and
/// `mask_visib/` (instance == id), 0/255. The GTs are the objects of `labels` in order, but
/// those fallen below the table, which are not drawn. Throws std::out_of_range for an asset
/// without an obj_id.
BopView MakeBopView(const View& view, const cv::Mat& depth_m, const SceneLabels& labels,
                    const std::map<std::string, int>& obj_ids, const std::string& split,
                    int scene_id, int im_id);

/// The scene id of a dataset-relative path under `bop/<split>/<scene>/`, if it is one.
std::optional<int> BopSceneOf(const std::string& rel);

/// `scene_camera.json`, `scene_gt.json` and `scene_gt_info.json` of one scene from its views'
/// entries (MakeBopView), keyed by image id in numeric order.
std::vector<BopFile> BopSceneFiles(const std::string& split, int scene_id,
                                   const std::vector<Json>& entries);

}  // namespace simip::sim
