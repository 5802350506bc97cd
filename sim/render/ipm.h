#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "core/camera.h"
#include "core/view.h"

namespace simip::sim {

/// Pixel of `to` that sees the same point of the table plane z = 0 as pixel (u, v) of `from`
/// (homogeneous 3×3: `to` ~ H · (u, v, 1)). Both cameras are pinholes, so the plane maps by a
/// homography H = K_to [r1 r2 t]_to ([r1 r2 t]_from)⁻¹ K_from⁻¹.
cv::Matx33d TableHomography(const Camera& from, const Camera& to);

/// Inverse perspective mapping (the paper's §V): a top view made from side views alone. Each
/// side view is mapped onto the table plane as the `top` camera sees that plane (looking
/// straight down, that is an orthographic map of the table at f / height px per metre) and the
/// views are blended, each weighted by how squarely and how closely it sees the point
/// (cos θ / d²). Everything above the plane smears away from the camera that saw it; the paper
/// corrects that with a U-Net, which is not part of this step.
struct IpmView {
  cv::Mat rgb;       ///< CV_8UC3 BGR, the blend
  cv::Mat instance;  ///< CV_16UC1, the instance label of the best-weighted view at each pixel
  cv::Mat views;     ///< CV_8UC1, how many side views see each pixel (0 = none)
};
IpmView InversePerspectiveTopView(const std::vector<View>& sides, const Camera& top);

}  // namespace simip::sim
