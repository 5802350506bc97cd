#include "loop/planner_view.h"

#include <opencv2/imgproc.hpp>

#include "core/camera.h"
#include "core/errors.h"
#include "planner/learned/plugin.h"
#include "sim/render/capture.h"
#include "sim/render/ipm.h"

namespace simip::loop {

PlannerView::PlannerView(const std::string& kind, const std::string& perception,
                         const std::string& models_dir, double scale)
    : kind_(kind), scale_(scale) {
  if (kind != "top" && kind != "ipm" && kind != "ipm-corrected") {
    throw InputError("--view", 0, "",
                     "unknown view '" + kind + "' (" + std::string(kViewKinds) + ")");
  }
  if (kind != "top" && perception != "learned" && perception != "learned-flat") {
    throw InputError("--view", 0, "",
                     "the " + kind +
                         " view is made from side cameras and has no label images or depth: "
                         "plan on it with --perception learned (got '" +
                         perception + "')");
  }
  if (kind == "ipm-corrected") {
    corrector_ =
        planner::learned::Plugin().make_ipm_corrector(models_dir + "/ipm_correction.pt", 1);
  }
}

PlannerView::~PlannerView() = default;

View PlannerView::Make(const View& top, const std::vector<sim::BodyState>& states,
                       const sim::AssetCatalogue& catalogue, sim::Renderer& renderer) const {
  if (is_top()) return top;
  // The side cameras at half the loop's scale, colour only.
  sim::RenderFlags flags;
  flags.labels = false;
  flags.amodal = false;
  const CameraRig rig = CameraRig::Default(0.5 * scale_);
  const sim::Capture cap = sim::CaptureState(states, catalogue, renderer, rig, true, {}, flags);
  const std::vector<View> sides(cap.views.begin() + 1, cap.views.end());
  if (!mapper_)
    mapper_ = std::make_unique<sim::IpmMapper>(sim::CamerasOf(sides), cap.views[0].camera);
  cv::Mat rgb = mapper_->Map(sides).rgb;
  if (corrector_)
    rgb = planner::learned::Plugin().correct_ipm(*corrector_, mapper_->Warp(sides), rgb);
  View v;
  v.camera = top.camera;
  cv::resize(rgb, v.rgb, top.rgb.size(), 0, 0, cv::INTER_LINEAR);
  return v;
}

}  // namespace simip::loop
