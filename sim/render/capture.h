#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/camera.h"
#include "core/labels.h"
#include "core/view.h"
#include "sim/physics/world.h"
#include "sim/render/renderer.h"

namespace simip::sim {

/// Views of one scene state from a camera rig, with the labels of every object.
struct Capture {
  std::vector<View> views;  ///< views[0] = top, then side0…side3 when rendered
  SceneLabels labels;
};

/// Drawables for a world state (instance id = BodyState::id).
std::vector<Drawable> DrawablesFromState(const std::vector<BodyState>& states);

/// Labels (`labels.json`) of a state: cameras, objects with top-view bbox and visible pixels,
/// compartments (part numbers of the box floors).
SceneLabels MakeLabels(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                       const std::vector<View>& views);

/// Renders the top camera (and the side cameras when `all_cameras`), in `look` when it is on
/// (its camera effects not applied: ApplyOptics, ApplyJpeg).
Capture CaptureState(const std::vector<BodyState>& states, const AssetCatalogue& catalogue,
                     Renderer& renderer, const CameraRig& rig, bool all_cameras,
                     const Appearance& appearance = {}, const RenderFlags& flags = {},
                     const Look& look = {});

/// Writes `<dir>/<camera>/rgb.png, depth.png (uint16 mm), instance.png (uint16), class.png,
/// affordance.png, part.png, amodal/<id>.png` for every view and `<dir>/labels.json`.
/// Every file is written atomically.
void WriteCapture(const std::string& dir, const Capture& capture);

/// Writes `<dir>/ipm/rgb.png`, `instance.png` (uint16) and `views.png` (side views per pixel):
/// the top view made from the four side views by inverse perspective mapping. Needs a capture
/// with all cameras (views[1..4]); the top camera gives the output geometry.
void WriteIpm(const std::string& dir, const Capture& capture);

/// Writes one view's images under `dir` (no labels.json).
/// Colour previews of a view's label images, which look black in a viewer: (kind, BGR image)
/// for depth (near bright), instance, class, part (when there is one) and affordance.
std::vector<std::pair<std::string, cv::Mat>> LabelPreviews(const View& view);
void WriteView(const std::string& dir, const View& view);

/// `--channels LIST`: the geometry channels to render besides the labels (normals, nocs).
/// Throws InputError on an unknown name.
void ParseChannels(const std::string& list, RenderFlags* flags);

}  // namespace simip::sim
