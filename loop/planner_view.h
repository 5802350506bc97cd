#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/view.h"
#include "sim/physics/world.h"
#include "sim/render/renderer.h"
#include "sim/spec/asset.h"

namespace simip::planner::learned {
class IpmCorrector;
}
namespace simip::sim {
class IpmMapper;
}

namespace simip::loop {

/// Which top view the planner sees (`--view`): the top camera's render (`top`), the top view
/// made from the four side cameras by inverse perspective mapping (`ipm`), or that view
/// corrected by the learned U-Net (`ipm-corrected`, models/learned/ipm_correction.pt). The IPM
/// views are made from side cameras at half the loop's resolution (the rig the correction was
/// trained on) and scaled up to the top camera's size; they carry no label images or depth, so
/// they need a perception that reads RGB alone. The executor and the judge are unchanged.
class PlannerView {
 public:
  /// Throws InputError for an unknown kind, a perception that reads more than RGB with an IPM
  /// view, or missing/bad correction weights (`models_dir`/ipm_correction.pt).
  PlannerView(const std::string& kind, const std::string& perception, const std::string& models_dir,
              double scale);
  ~PlannerView();
  const std::string& kind() const { return kind_; }
  bool is_top() const { return kind_ == "top"; }
  /// The view for `states` whose true top render is `top` (returned as is for `top`).
  View Make(const View& top, const std::vector<sim::BodyState>& states,
            const sim::AssetCatalogue& catalogue, sim::Renderer& renderer) const;

 private:
  std::string kind_;
  double scale_;
  /// shared_ptr: destructible where the type is incomplete (builds without libtorch).
  std::shared_ptr<const planner::learned::IpmCorrector> corrector_;
  mutable std::unique_ptr<sim::IpmMapper> mapper_;  ///< built on first use (the rig is fixed)
};

/// The valid `--view` names.
inline constexpr const char* kViewKinds = "top | ipm | ipm-corrected";

}  // namespace simip::loop
