#include "planner/plan_input.h"

#include <array>
#include <cmath>

namespace simip::planner {
namespace {

/// Marks `keys` as known (whatever their type) so that Finish() reports only foreign ones.
void Ignore(JsonObjectReader& r, const JsonNode& node, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    if (const JsonNode* n = node.Find(k)) r.Node(k, false, n->type);
  }
}

std::optional<PlanStatus> StatusFromName(const std::string& s) {
  for (PlanStatus p : {PlanStatus::kSolved, PlanStatus::kAlreadyPacked, PlanStatus::kNoValidAction,
                       PlanStatus::kTimeout}) {
    if (s == PlanStatusName(p)) return p;
  }
  return std::nullopt;
}

}  // namespace

Plan PlanFromJson(const JsonNode& root, const std::string& file) {
  ProblemList problems;
  Plan plan;
  plan.status = PlanStatus::kSolved;
  plan.method = "external";
  plan.perception = "external";
  if (root.type != JsonNode::Type::kObject) {
    problems.Add(file, root.line, "", "a plan is a JSON object with \"steps\"");
    problems.ThrowIfAny();
  }
  JsonObjectReader r(root, file, "", problems);
  if (auto status = r.String("status", false)) {
    if (auto s = StatusFromName(*status)) {
      plan.status = *s;
    } else {
      r.Problem("status", "expected solved, already_packed, no_valid_action or timeout");
    }
  }
  if (auto method = r.String("method", false)) plan.method = *method;
  Ignore(r, root,
         {"format", "perception", "completion", "seed", "objects_outside", "objects_remaining",
          "timing_ms", "imagined_success", "checks", "nodes", "conflict_threshold_px"});
  if (const JsonNode* steps = r.Node("steps", true, JsonNode::Type::kArray)) {
    for (size_t i = 0; i < steps->items.size(); ++i) {
      const JsonNode& n = steps->items[i];
      const std::string ctx = "steps[" + std::to_string(i) + "]";
      if (n.type != JsonNode::Type::kObject) {
        problems.Add(file, n.line, ctx, "a step is an object");
        continue;
      }
      JsonObjectReader s(n, file, ctx, problems);
      PlanStep st;
      st.image.clear();
      const auto grasp = s.Numbers("grasp_world", true, 3, -10.0, 10.0);
      const auto place = s.Numbers("place_world", true, 3, -10.0, 10.0);
      if (grasp) st.grasp_world = Eigen::Vector3d((*grasp)[0], (*grasp)[1], (*grasp)[2]);
      if (place) st.place_world = Eigen::Vector3d((*place)[0], (*place)[1], (*place)[2]);
      if (auto rot = s.Number("rotate_deg", false, -3600.0, 3600.0)) {
        st.rotate_deg = static_cast<int>(std::lround(*rot));
        if (std::abs(*rot - st.rotate_deg) > 1e-9) {
          s.Problem("rotate_deg", "whole degrees only");
        }
      }
      if (auto flip = s.Bool("flip", false)) st.flip = *flip;
      if (auto action = s.String("action", false)) {
        if (*action != "pick_and_place") s.Problem("action", "only \"pick_and_place\" is known");
      }
      if (auto object = s.String("object", false)) st.object = *object;
      if (auto target = s.String("target", false)) st.target = *target;
      if (auto cls = s.String("class", false)) st.cls = ClassFromName(*cls);
      Ignore(s, n,
             {"grasp_bbox", "place_bbox", "place_px", "placed_bbox", "conflict_px", "conflict_rule",
              "threshold_px", "verdict", "image", "target_class", "valid"});
      s.Finish();
      plan.steps.push_back(st);
    }
  }
  r.Finish();
  problems.ThrowIfAny();
  return plan;
}

Plan LoadPlanFile(const std::string& path) { return PlanFromJson(LoadJsonFile(path), path); }

}  // namespace simip::planner
