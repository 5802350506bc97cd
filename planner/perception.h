#pragma once

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "core/view.h"
#include "planner/observation.h"
#include "planner/pose_dictionary.h"
#include "planner/scene.h"

namespace simip::planner {

/// Completes occluded objects for BuildParsedScene from the image alone (the learned one is
/// learned::LearnedCompleter, PCNet-M + PCNet-C): where it is set, the amodal labels and the
/// pose dictionary's appearance are not used for completion.
class Completer {
 public:
  virtual ~Completer() = default;
  /// Whole-object masks (image-sized CV_8UC1, 255 = object) of the objects of `instance`
  /// (CV_16UC1) that other objects occlude, by id. `skip` (the box) is neither completed nor an
  /// occluder.
  virtual std::map<int, cv::Mat> Amodal(const cv::Mat& bgr, const cv::Mat& instance,
                                        int skip) const = 0;
  /// Fills patch `a` (at `box` of the image, of class `cls`): the BGR of its `hidden` pixels,
  /// and the affordances of its hidden pixels from the segmenter run again on the completed
  /// object. `visible`, `hidden`: box-sized CV_8UC1.
  virtual void Fill(const cv::Mat& bgr, cv::Rect box, ObjectClass cls, const cv::Mat& visible,
                    const cv::Mat& hidden, Appearance& a) const = 0;
};

struct PerceptionOptions {
  /// Learned perception: report an object of a class the weights do not know as kUnknown
  /// where the detector's weak evidence is split between classes (LearnedModels::Run); off:
  /// such an object stays undetected. Never named as one of the known classes either way.
  bool unknown_objects = false;
  /// Complete occluded objects from their amodal extent, taking the hidden pixels' appearance
  /// from the pose dictionary (`on`); `off` keeps only visible pixels (the paper's
  /// `simip-nocompletion` ablation).
  bool completion = true;
  /// When set (and `completion`): the completion that reads the image alone (`--completion
  /// learned`); else the amodal labels and the dictionary (`--completion oracle`).
  std::shared_ptr<const Completer> completer;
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
  /// Pixels around each object mask that the background fill (RGB, depth, affordance, part)
  /// also replaces: 0 for exact label masks; the learned perception uses 3, since a mask a pixel
  /// short of an object's edge would leave that edge's depth (a rim 5 cm up) to be spread under
  /// the object as its support.
  int mask_margin_px = 0;
  /// Learned perceptions: the box's compartments from a fitted layout (box_layout.h) — dividers
  /// straight through what hides or blurs them, compartments that objects hide whole — instead
  /// of the segmenter's connected place-on regions alone.
  bool box_layout = true;
};

/// Turns a top view into a ParsedScene. Implementations: OraclePerception (label images) and
/// learned::LearnedPerception (RGB, networks); MakePerception (perception_factory.h) names them.
class Perception {
 public:
  virtual ~Perception() = default;
  /// Parses an observation that holds (at least) the channels() this perception declares.
  virtual ParsedScene Parse(const Observation& observation) const = 0;
  /// "oracle", "learned", … (written to plan.json `perception`).
  virtual std::string name() const = 0;
  /// The label channels it reads (ObservationChannel bits); RGB and the camera always.
  virtual unsigned channels() const = 0;
  /// "learned", "oracle" or "off" (written to plan.json `completion`).
  virtual std::string completion() const = 0;
};

/// The completion `options` select: "off", "learned" (a completer) or "oracle".
std::string CompletionName(const PerceptionOptions& options);

/// Perfect perception from the renderer's label images (instance, class, affordance, part,
/// amodal, depth) — isolates planning errors. Names come from the identity channel when it
/// holds them, otherwise from the class image ("cup_3"); an object's pose (lying or standing)
/// is read from its height in the depth image against the pose dictionary, never from labels.
class OraclePerception : public Perception {
 public:
  explicit OraclePerception(PerceptionOptions options = {}) : options_(std::move(options)) {}
  ParsedScene Parse(const Observation& observation) const override;
  std::string name() const override { return "oracle"; }
  unsigned channels() const override { return kOracleChannels; }
  std::string completion() const override { return CompletionName(options_); }
  const PerceptionOptions& options() const { return options_; }

 private:
  PerceptionOptions options_;
};

/// What lies under the objects inside the box according to a fitted layout (box_layout.h),
/// used there in place of the nearest-pixel fill.
struct BoxBackground {
  cv::Mat valid;       ///< CV_8UC1, 255 where the layout decides
  cv::Mat affordance;  ///< CV_8UC1
  cv::Mat part;        ///< CV_8UC1
  cv::Mat depth;       ///< CV_32FC1 (empty: the fill's depth stays)
};

/// Label images of a top view, from the renderer (oracle) or from networks (learned): what the
/// layer builder needs. Images are full-view sized; optional ones may be empty.
struct LabelMaps {
  cv::Mat instance;    ///< CV_16UC1 object id, 0 = none (required)
  cv::Mat class_id;    ///< CV_8UC1 ObjectClass (required)
  cv::Mat affordance;  ///< CV_8UC1 AffordanceBit mask (empty: none)
  cv::Mat part;        ///< CV_8UC1 compartment numbers (empty: none)
  cv::Mat depth;       ///< CV_32FC1 metres (empty: no depth; layers stay flat)
  const std::map<int, cv::Mat>* amodal = nullptr;  ///< id → whole-object mask (may be null)
  Identity identity;                               ///< names (empty maps: class-based names, "box")
  /// Pose per object id when the perception knows it (else read from depth, else lying).
  std::map<int, bool> vertical;
  /// Per object id, where a perception that fitted a model to it put the model's origin (world
  /// xy): the layer's 3-D model is built about it (else under the centre of its top surface).
  std::map<int, Eigen::Vector2d> axis;
  /// Under the objects inside the box (may be null: the nearest-pixel fill).
  const BoxBackground* box_under = nullptr;
};

/// Builds the parsed scene (background inpainted, object layers with completion, affordances,
/// structure) from `rgb`, the camera and label maps. Both perceptions call it.
ParsedScene BuildParsedScene(const cv::Mat& rgb, const Camera& camera, const LabelMaps& maps,
                             const PerceptionOptions& options);

/// Whether an object called `name` whose top is `observed_height_m` above its support stands
/// vertical: the dictionary pose whose height is closer (false without both poses).
bool EstimateVertical(const PoseDictionary* dictionary, const std::string& name,
                      const Camera& camera, double observed_height_m);

/// Layers drawn in occlusion order and stacking (parent/children) derived from masks: A rests
/// in/on B when A occludes B and A's centroid lies inside B's mask. Exposed for other
/// perceptions and tests.
void DeriveStructure(ParsedScene& scene, const std::map<int, cv::Mat>& visible_in_bbox);

}  // namespace simip::planner
