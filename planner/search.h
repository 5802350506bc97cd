#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/grasp_geometry.h"
#include "core/view.h"
#include "planner/imagination.h"
#include "planner/perception.h"
#include "planner/pose_dictionary.h"
#include "planner/scene.h"

namespace simip::planner {

/// `greedy`: the paper's search read literally — random object, random place region, the first
/// valid rotation/flip is taken and never revised; it stops at the first scene where nothing
/// can be placed. `dfs`: the same randomised depth-first search with backtracking (its first
/// descent is `greedy`; a dead end returns to the latest choice), within the node budget.
/// `best-first`: ours — most constrained object first, best-fitting region first, backtracking.
/// `random`: the paper's baseline.
enum class SearchMethod { kGreedy, kDfs, kBestFirst, kRandom };
const char* SearchMethodName(SearchMethod m);
std::optional<SearchMethod> SearchMethodFromName(const std::string& name);

/// Expected outcomes of planning (never exceptions).
enum class PlanStatus { kSolved, kAlreadyPacked, kNoValidAction, kTimeout };
const char* PlanStatusName(PlanStatus s);

struct PlannerOptions {
  SearchMethod method = SearchMethod::kDfs;
  uint64_t seed = 0;
  ValidityOptions validity;
  int rotation_step_deg = 15;
  bool allow_flip = true;
  /// Extra target pixels per place region besides its most free point.
  int jitter_points = 4;
  /// Prefer room. At a place point, take the valid (flip, rotation) whose footprint grown by
  /// ValidityOptions::room_m touches least (then the fewest conflict pixels) instead of the first
  /// valid one, and where that still touches something, try the point moved by a few
  /// millimetres. Across an object's targets (greedy's choice, dfs's order of descent): into
  /// compartments before into containers, then the roomier; best-first keeps its own order. All
  /// stay inside the paper's rule (fewer than 30 px). Off: the first valid placement in the
  /// shuffled order, as the paper reads.
  bool least_conflict = true;
  /// Budget of validity checks over the whole search; exceeding it gives `timeout`.
  int64_t max_checks = 400000;
  /// dfs, best-first: budget of expanded scenes (backtracking).
  int max_nodes = 400;
  /// dfs: restarts. A run that has expanded Luby's sequence (1 1 2 1 1 2 4 …) times this many
  /// scenes starts again from the first scene with other random choices, within the same
  /// budget; placements that failed stay failed. 0: one run, as the paper reads.
  int restart_unit = 25;
};

/// One step of the plan (docs/outputs.md, plan.json steps[]).
/// The plan format this version writes and reads: steps state the gripper's poses.
constexpr const char* kPlanFormat = "simip-plan/2";

struct PlanStep {
  std::string action = "pick_and_place";
  int object_id = 0;
  std::string object;
  ObjectClass cls = ObjectClass::kNone;
  /// The wrist's turn (degrees, CCW seen from above) about the vertical through the contact
  /// point; with `flip`, after the roll.
  double rotate_deg = 0;
  /// The turn imagination applied (the search's action: relative to the heading, or with a flip
  /// to the pose dictionary's); what re-imagining the step needs.
  int imagined_rotate_deg = 0;
  bool flip = false;
  /// With `flip`: the roll's horizontal axis (world, unit), +90° about it through the contact.
  Eigen::Vector3d flip_axis = Eigen::Vector3d::UnitY();
  std::string target;        ///< "box_a/compartment_2", an object name, or "table"
  std::string target_class;  ///< "compartment" or the target object's class
  int target_layer = 0;
  cv::Rect grasp_bbox;   ///< object before the step, px
  cv::Rect place_bbox;   ///< target (compartment or object) before the step, px
  cv::Rect placed_bbox;  ///< object after the step, px
  cv::Point place_px;    ///< where the object's bbox centre lands
  /// m, world: where the planner expects the object's footprint centre to end (on the surface
  /// under it); a report, the gripper goes by place_gripper_world.
  Eigen::Vector3d place_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d grasp_world = Eigen::Vector3d::Zero();  ///< m, the gripper's contact point
  /// m, world: where the contact point goes, from the perceived object (never from truth).
  Eigen::Vector3d place_gripper_world = Eigen::Vector3d::Zero();
  /// m, world: the perceived object's footprint centre on its support at the grasp (reported;
  /// a plan from elsewhere may give it instead of place_gripper_world).
  Eigen::Vector3d object_world = Eigen::Vector3d::Zero();
  double release_height_m = kDefaultReleaseHeightM;   ///< the gripper opens this far above
  Eigen::Vector2d size_mm = Eigen::Vector2d::Zero();  ///< object's bbox on the table
  int conflict_px = 0;                                ///< obstruct pixels the validity rule counted
  std::string conflict_rule;  ///< footprint_3d | mask_2d: which rule decided
  bool valid = true;
  std::string verdict = "valid";
  std::string image;  ///< "step_01.png"
};

/// A tried branch of the planning tree (for tree.png and explanations).
struct TreeBranch {
  int step = 0;  ///< column: 0 = first action
  Action action;
  std::string object;
  int conflict_px = 0;
  bool valid = false;
  bool chosen = false;  ///< on the returned plan
  std::string verdict;
  std::shared_ptr<const ParsedScene> before;  ///< the scene the action was imagined on
  std::shared_ptr<const ParsedScene> after;   ///< the scene it led to, if the search went on
};

struct PlanTiming {
  double perception = 0, search = 0, total = 0;  ///< ms
};

struct Plan {
  PlanStatus status = PlanStatus::kNoValidAction;
  std::string method;
  std::string perception = "oracle";
  std::string completion = "oracle";  ///< learned | oracle | off
  uint64_t seed = 0;
  std::vector<std::string> objects_outside;  ///< names, before planning
  std::vector<std::string> remaining;        ///< names still outside at the end
  std::vector<PlanStep> steps;
  PlanTiming timing_ms;
  int64_t checks = 0;  ///< validity checks spent
  int nodes = 0;       ///< scenes expanded
  int restarts = 0;    ///< dfs: runs started again (PlannerOptions::restart_unit)
  /// Imagined scenes: scenes[0] the parsed initial scene, scenes[k] after step k. Per-object
  /// masks: scenes[k]->ComposeInstance() or its layers.
  std::vector<std::shared_ptr<const ParsedScene>> scenes;
  std::vector<TreeBranch> tree;
  const PoseDictionary* dictionary = nullptr;  ///< used to re-imagine tree branches
  int threshold_px = 0;

  /// Nothing outside in the final imagined scene and every step valid.
  bool imagined_success() const;
};

/// Plans on a parsed scene. `dictionary` (flips) may be null and must outlive the plan.
Plan RunPlanner(const ParsedScene& scene, const PoseDictionary* dictionary,
                const PlannerOptions& options);

/// Perception + planning, timed (`timing_ms.perception`, `search`, `total`).
Plan PlanView(const Observation& observation, const Perception& perception,
              const PoseDictionary* dictionary, const PlannerOptions& options);

/// Where the gripper takes layer `l` of `scene` (world, m; a ray straight down through it):
/// above the middle of its 3-D footprint at its top when nothing rests in it and the object is
/// seen there; else on its highest visible band away from what rests in it (a rim); layers
/// without a model at their bbox centre when their top is seen there.
Eigen::Vector3d GraspPoint(const ParsedScene& scene, const Layer& l);

/// Objects outside the box in the plan's final imagined scene (top-level objects whose centroid
/// is outside the box region).
int ImaginedOutsideCount(const Plan& plan);

/// Re-imagines the plan from scenes[0] and re-checks every step with the planner's validity
/// rules; returns the index of the first invalid step, or -1 when all are valid.
int FirstInvalidStep(const Plan& plan, const PlannerOptions& options);

/// Instance map (CV_16U layer ids, visible surface) of the imagined scene after step k (k = 0:
/// the parsed initial scene); empty if k is out of range.
cv::Mat ImaginedInstance(const Plan& plan, size_t k);

/// Whole-object masks (CV_8U 255, image-sized, ignoring occlusion, like the renderer's amodal
/// masks) of every object in the imagined scene after step k, by object name.
std::map<std::string, cv::Mat> ImaginedMasks(const Plan& plan, size_t k);

}  // namespace simip::planner
