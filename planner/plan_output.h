#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "core/io.h"
#include "planner/search.h"

namespace simip::planner {

/// plan.json (docs/outputs.md): format (kPlanFormat), status, method, perception, seed,
/// objects_outside, steps[] (action, object, class, rotate_deg, flip, flip_axis with a flip,
/// target, grasp_bbox, place_bbox, place_px, place_world, grasp_world, place_gripper_world,
/// object_world, release_height_m, conflict_px, image), timing_ms {perception, search, total}. With
/// `extras` it also has objects_remaining, imagined_success, checks, nodes, conflict_threshold_px
/// and per step target_class, placed_bbox, valid, verdict.
Json PlanToJson(const Plan& plan, bool extras = false);

/// The symbolic plan as in the paper's Algorithm 1 (Grasp / Flip / Rotate / Place_at lines with
/// Bbox(name, image_k)), then one English sentence per step with centres in mm (world/table
/// frame) and the object's size in mm, then the status.
std::string PlanToText(const Plan& plan);

/// The imagined scene after step k (k ≥ 1) with the moved object circled in red and its target
/// marked by a green pointer (the paper's Fig. 5).
cv::Mat RenderStepImage(const Plan& plan, size_t k);

/// The planning tree: one column per step, tried branches as thumbnails, failed ones crossed
/// in red, the chosen path in red dashed boxes (the paper's Fig. 5).
cv::Mat RenderTree(const Plan& plan, int thumb_width = 256, int max_branches_per_step = 8);

/// What perception made of the first view: the parsed scene, faded, each compartment tinted
/// and numbered as the plan's targets name them, each object outlined and named ("(v)":
/// standing).
cv::Mat RenderParse(const ParsedScene& scene);

/// Writes plan.json, plan.txt, step_00.png (`initial_rgb`, the real render; the parsed scene
/// when empty), step_01.png…, tree.png and parse.png into `dir`, each atomically. Throws
/// std::runtime_error when a file cannot be written.
void WritePlanOutputs(const std::string& dir, const Plan& plan, const cv::Mat& initial_rgb = {},
                      bool json_extras = true);

}  // namespace simip::planner
