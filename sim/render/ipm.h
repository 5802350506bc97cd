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

/// The cameras of `views`, in order (what IpmMapper is built from).
std::vector<Camera> CamerasOf(const std::vector<View>& views);

/// The same mapping with everything that depends only on the cameras precomputed: per side
/// view its fixed-point sampling map (cv::remap), its blend weight normalised over the views,
/// and for the labels the view with the largest weight at each pixel. Build once per rig, then
/// Map() each frame: one remap and one weighted sum per view (weights in 1/256, summing to
/// exactly 256 where a pixel is seen, so colours are within one grey level of the float blend),
/// on two threads, each filling half of the rows. InversePerspectiveTopView builds
/// one on every call.
class IpmMapper {
 public:
  IpmMapper(const std::vector<Camera>& sides, const Camera& top);
  /// `sides` must be seen by the cameras given to the constructor, in the same order.
  IpmView Map(const std::vector<View>& sides) const;
  /// Each side view mapped onto the table plane alone (CV_8UC3, top-view sized, black where that
  /// view does not see the plane): the stacked input of the learned IPM correction.
  std::vector<cv::Mat> Warp(const std::vector<View>& sides) const;
  /// Per pixel, how many side views see it (as IpmView::views).
  const cv::Mat& views() const { return views_; }
  /// A picture of the coverage (CV_8UC3 BGR): the colour of the side camera that sees the pixel
  /// most squarely — whose labels `instance` takes there — (1 red, 2 green, 3 blue, 4 yellow),
  /// brighter the more cameras see it (CoverageBrightness), black where none does.
  cv::Mat CoveragePicture() const;
  /// 0 for no camera, 0.4 for one, up to 1 when all `cameras` see the pixel.
  static double CoverageBrightness(int seen_by, int cameras);

 private:
  struct PerView {
    cv::Mat map1, map2;  ///< cv::convertMaps fixed-point maps, inside `roi` only
    cv::Mat weight3;     ///< CV_16UC1 roi.height × 3·roi.width: the weight in 1/256, per channel
    cv::Rect roi;        ///< top-view pixels this view sees
  };
  cv::Size size_;
  std::vector<PerView> views_map_;
  cv::Mat best_;  ///< CV_8UC1 index + 1 of the best-weighted view (0 = none)
  /// CV_32SC1 (best view + 1) << kIndexBits | its nearest source pixel (y·width + x); 0 = none.
  cv::Mat source_;
  static constexpr int kIndexBits = 23;
  static constexpr int32_t kIndexMask = (1 << kIndexBits) - 1;
  cv::Mat views_;  ///< CV_8UC1 count
};

}  // namespace simip::sim
