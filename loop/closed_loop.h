#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io.h"
#include "core/labels.h"
#include "loop/perception_audit.h"
#include "planner/observation.h"
#include "planner/search.h"
#include "sim/dataset/generator.h"
#include "sim/physics/executor.h"
#include "sim/physics/judge.h"
#include "sim/render/renderer.h"
#include "sim/spec/scene_spec.h"

namespace simip::loop {

/// A benchmark method: a search, completion on/off, open or closed loop.
struct Method {
  std::string name;  ///< "simip", "simip-nocompletion", "simip-norestart", "best-first", …
  planner::SearchMethod search = planner::SearchMethod::kDfs;
  bool completion = true;
  bool replan = false;
  /// dfs: restarts at the cutoff (planner::PlannerOptions::restart_unit); simip-norestart: one run.
  bool restarts = true;
};
/// The methods of docs/methods.md by name; nullopt if unknown.
std::optional<Method> MethodFromName(const std::string& name);
std::vector<std::string> MethodNames();

/// The observation of the current render with the given channels (the wall's only door).
using ObserveFn = std::function<planner::Observation(unsigned channels)>;

/// A planner outside simip (`simip execute`, `--planner-cmd`): asked once per plan, with a way
/// to observe the render with the channels it declares; its plan has no imagined scenes, so a
/// run has no fidelity figures. Throwing ExternalPlannerError makes the run's failure class
/// `planner_error` (nothing is executed).
struct ExternalPlanner {
  std::string name;  ///< method name in run.json ("external", "execute")
  std::function<planner::Plan(const ObserveFn& observe, uint64_t seed)> plan;
  /// A closed-loop planner (`simip-planner/3`), after each executed step: asked with the new
  /// observation, it returns the plan to go on with (a new plan, one step, or no step: done),
  /// or nullopt to go on with the rest of the current plan. Unset, or nullopt always, for an
  /// open-loop planner. Throws ExternalPlannerError as `plan` does.
  std::function<std::optional<planner::Plan>(const ObserveFn& observe, int executed)> next;
};
class ExternalPlannerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoopOptions {
  Method method;
  uint64_t seed = 0;
  double scale = 1.0;       ///< camera resolution scale (1 = 1024×768)
  bool keep_images = true;  ///< keep imagined/actual images for compare_step_k.png
  bool timing = true;       ///< false: all timing fields are 0 (byte-identical outputs)
  int max_steps = 12;       ///< executed steps at most (re-planning may go on)
  sim::ExecutorOptions executor;
  std::string perception =
      "oracle";            ///< oracle | learned | learned-rgbd (planner/perception_factory.h)
  std::string models_dir;  ///< learned weights (detector.pt, segmenter.pt)
  /// learned | oracle | off | on (planner/perception_factory.h); a method without completion
  /// (simip-nocompletion) is off whatever this says.
  std::string completion = "on";
  std::string view = "top";      ///< top | ipm | ipm-corrected (loop/planner_view.h)
  bool box_layout = true;        ///< PerceptionOptions::box_layout
  bool unknown_objects = false;  ///< PerceptionOptions::unknown_objects
  /// The look of every render of the run (off: the flat look the networks were trained on):
  /// the kinds of `--randomize` that apply to a render (lighting, table and the dataset
  /// look's), drawn from `look_seed`; `--shadows on`; `--textures`.
  sim::Randomize look;
  bool look_shadows = false;
  /// Loaded once per process (null: the built-in set): the renderer keeps every texture it
  /// was given, by its address.
  std::shared_ptr<const sim::TextureSet> look_textures;
  uint64_t look_seed = 0;
  double noise_pos_mm = 0;   ///< --exec-noise: σ on grasp and place points (seeded per step)
  double noise_yaw_deg = 0;  ///< σ on the wrist's turn
  std::shared_ptr<const ExternalPlanner> external;  ///< set: plans come from outside
};

/// Identity channel (names only) from the renderer's labels; poses are not copied.
planner::Identity IdentityFromLabels(const SceneLabels& labels);

/// One object's physical state as run.json records it (enough to re-judge).
struct ObjectRecord {
  sim::BodyState state;
  sim::ObjectVerdict verdict;
};

/// What happened in one executed step.
struct StepRecord {
  planner::PlanStep planned;
  sim::ExecutionResult exec;
  bool executed_ok = false;
  /// "" or grasp_missed | wrong_object | fell_off | dropped | not_released | moving | tipped |
  /// pose | missed_target | disturbed
  std::string failure;
  /// The judge's side of the grasp: the body the gripper held (State() order, -1 none), what
  /// rested in it, and the pose the plan asks for (its pose before, turned over by a flip).
  int body = -1;
  std::vector<int> carried;
  bool vertical = false;
  std::string grasped;               ///< name of the body the gripper took ("" if none)
  double grasp_match_iou = 0;        ///< its visible mask vs the planned object's, before the step;
                                     ///< external plans: 1 or 0 by name, -1 (unchecked) without one
  sim::PlaceUnder target;            ///< what lay under the plan's place point before the step
  std::string ended_kind, ended_in;  ///< where the grasped object is after the step
  bool fidelity = false;             ///< the moved object has a mask in imagination or physics
  double mask_iou = 0;               ///< moved object, imagined vs rendered (fidelity only)
  double centroid_err_mm = 0;        ///< moved object, on the table plane (-1: a mask is empty)
  double psnr_db = 0;                ///< whole top view
  double psnr_moved_db = 0;          ///< inside the moved objects' union box
  std::vector<ObjectRecord> after;   ///< every object's state after the step
  std::map<std::string, double> iou_per_object;
  cv::Mat imagined_rgb, actual_rgb;
};

struct RunResult {
  std::string scene;  ///< file, or "random:<seed>"
  std::string method;
  uint64_t seed = 0;
  planner::Plan plan;  ///< the first plan (for simip-replan: the plan made on the initial view)
  /// The dictionary the plans refer to when the scene's user assets added entries to the one
  /// given (kept alive with the plans); null otherwise.
  std::shared_ptr<const planner::PoseDictionary> dictionary;
  int replans = 0;
  std::vector<StepRecord> steps;
  bool imagined_success = false;
  bool executed_success = false;  ///< strict judge (docs/judge.md) and every step as planned
  bool in_box_executed = false;   ///< lenient: every object's centre inside the box
  int objects_packed = 0, objects_total = 0;  ///< strict judge, final state
  std::vector<ObjectRecord> initial_state, final_state;
  sim::BodyState box;
  std::string view = "top";  ///< the top view the planner saw (LoopOptions::view)
  bool box_layout = false;   ///< a learned perception fitted the box's layout (LoopOptions)
  std::string perception;
  std::vector<std::string> outside_before, outside_after;
  std::string failure_class;  ///< "" | planning | physics:<reason> | perception | planner_error
  std::string planner_error;  ///< what an external planner did wrong
  /// A perception other than the oracle: its parse of the start against the labels.
  std::optional<PerceptionAudit> perception_audit;
  int physics_steps = 0;
  double plan_ms = 0, execute_ms = 0, render_ms = 0, total_ms = 0;
  cv::Mat initial_rgb, final_rgb;
  cv::Mat planner_view_rgb;  ///< what the first plan saw when the view is not `top`
  Camera top_camera;         ///< the camera of initial_rgb and the steps' actual images
};

/// Plans on the rendered scene, executes the plan in physics step by step, renders after each
/// step and compares imagination with what happened. Deterministic in (scene, options) apart
/// from the timing fields.
RunResult RunClosedLoop(const sim::SceneSpec& scene, const sim::AssetCatalogue& catalogue,
                        const planner::PoseDictionary* dictionary, sim::Renderer& renderer,
                        const LoopOptions& options);

/// What the gripper is told for a plan step: its poses, nothing else of the plan.
sim::GripperCommand GripperCommandOf(const planner::PlanStep& step);

/// run.json (docs/outputs.md).
Json RunToJson(const RunResult& run);

/// Re-judges a run from run.json: the recorded final state of every object and the steps'
/// verdicts. Returns the verdict; `problems` gets a line per disagreement with the file.
struct Rejudged {
  sim::SceneVerdict verdict;
  bool executed_success = false;
  bool steps_ok = true;
  std::vector<std::string> disagreements;
};
Rejudged RejudgeRun(const Json& run, const sim::AssetCatalogue& catalogue, const std::string& file);
/// imagined | actual | difference, side by side, with captions.
cv::Mat CompareImage(const StepRecord& step, const Camera& camera);
/// The step's grasp (green ring) and where the plan sends that contact point (red cross, joined
/// by a line) drawn on a copy of `image` seen by `camera`.
cv::Mat WithStepMarkers(const cv::Mat& image, const Camera& camera, const planner::PlanStep& step);
/// run.json, compare_step_k.png, and the plan's outputs (plan.json, plan.txt, step_k.png,
/// tree.png) under `dir`.
void WriteRunOutputs(const std::string& dir, const RunResult& run);

}  // namespace simip::loop
