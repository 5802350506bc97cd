#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/labels.h"
#include "core/view.h"
#include "planner/pose_dictionary.h"
#include "planner/scene.h"

namespace simip::planner {

struct PerceptionOptions {
  /// Complete occluded objects from their amodal extent, taking the hidden pixels' appearance
  /// from the pose dictionary (`on`); `off` keeps only visible pixels (the paper's
  /// `simip-nocompletion` ablation).
  bool completion = true;
  /// Used for completion and flips; may be null (then hidden pixels are inpainted).
  const PoseDictionary* dictionary = nullptr;
  /// Optional render of the empty table (and box) from the same camera; when given it is the
  /// background layer instead of inpainting.
  cv::Mat empty_background;
  /// How the background behind removed objects is filled (when no empty background is given):
  /// cv::inpaint with Navier–Stokes (default) or Telea. OpenCV 4.6's Telea brightens flat
  /// regions (+9…+24 grey levels at the centre of a filled 140 px disc on a uniform table),
  /// which leaves visible ghosts in imagined scenes and biases imagined-vs-rendered PSNR; NS
  /// reproduces a uniform table exactly.
  enum class Inpaint { kNavierStokes, kTelea };
  Inpaint inpaint = Inpaint::kNavierStokes;
  double inpaint_radius_px = 3.0;
  /// Perspective-aware imagination: give every layer a 3-D surface model from the depth image
  /// (see SurfaceModel). Off: layers move as flat patches, exactly as in the paper.
  bool perspective = true;
};

/// Turns a top view into a ParsedScene. Implementations: OraclePerception (label images); a
/// learned one (RGB only) later.
class Perception {
 public:
  virtual ~Perception() = default;
  /// `labels` may be null; perceptions that need it say so in their name().
  virtual ParsedScene Parse(const View& view, const SceneLabels* labels) const = 0;
  /// "oracle", "learned", … (written to plan.json `perception`).
  virtual std::string name() const = 0;
};

/// Perfect perception from the renderer's label images (instance, class, affordance, part,
/// amodal) — isolates planning errors. Names and poses come from `labels` when given,
/// otherwise from the class image ("cup_3").
class OraclePerception : public Perception {
 public:
  explicit OraclePerception(PerceptionOptions options = {}) : options_(std::move(options)) {}
  ParsedScene Parse(const View& view, const SceneLabels* labels) const override;
  std::string name() const override { return "oracle"; }
  const PerceptionOptions& options() const { return options_; }

 private:
  PerceptionOptions options_;
};

/// Layers drawn in occlusion order and stacking (parent/children) derived from masks: A rests
/// in/on B when A occludes B and A's centroid lies inside B's mask. Exposed for other
/// perceptions and tests.
void DeriveStructure(ParsedScene& scene, const std::map<int, cv::Mat>& visible_in_bbox);

}  // namespace simip::planner
