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
  if (auto format = r.String("format", false)) {
    if (*format != kPlanFormat) {
      r.Problem("format", "\"" + *format + "\" is not read here; plans are \"" + kPlanFormat +
                              "\": steps give the gripper's poses (docs/protocol.md)");
    }
  }
  Ignore(r, root,
         {"perception", "completion", "seed", "objects_outside", "objects_remaining", "timing_ms",
          "imagined_success", "checks", "nodes", "restarts", "conflict_threshold_px"});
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
      auto point = [&](const char* key, bool required) -> std::optional<Eigen::Vector3d> {
        const auto v = s.Numbers(key, required, 3, -10.0, 10.0);
        if (!v) return std::nullopt;
        return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
      };
      const auto grasp = point("grasp_world", true);
      const auto place_gripper = point("place_gripper_world", false);
      const auto object_at = point("object_world", false);
      const auto place = point("place_world", true);
      if (grasp) st.grasp_world = *grasp;
      if (place) st.place_world = *place;
      if (object_at) st.object_world = *object_at;
      if (auto rot = s.Number("rotate_deg", false, -3600.0, 3600.0)) st.rotate_deg = *rot;
      if (auto flip = s.Bool("flip", false)) st.flip = *flip;
      const bool has_axis = n.Find("flip_axis") != nullptr;
      if (const auto axis = point("flip_axis", false)) {
        if (std::abs(axis->z()) > 1e-6 || axis->head<2>().norm() < 1e-6) {
          s.Problem("flip_axis", "a horizontal direction [x, y, 0], not zero");
        } else {
          st.flip_axis = axis->normalized();
        }
      }
      const JsonNode* flip_node = n.Find("flip");
      const bool flip_read = !flip_node || flip_node->type == JsonNode::Type::kBool;
      if (has_axis && !st.flip && flip_read) {
        s.Problem("flip_axis", "given without \"flip\": true");
      } else if (!has_axis && st.flip) {
        s.Problem("flip_axis", "missing: a flip rolls 90° about this horizontal axis [x, y, 0]");
      }
      if (auto h = s.Number("release_height_m", false, 0.0, 0.1)) st.release_height_m = *h;
      // Where the contact point goes: given, or derived from what the plan believed (a
      // problem with a key that is there is reported by its own reader above).
      if (n.Find("place_gripper_world") != nullptr) {
        if (place_gripper) st.place_gripper_world = *place_gripper;
      } else if (st.flip) {
        s.Problem("place_gripper_world",
                  "missing: after a flip, where the contact point goes depends on the object's "
                  "shape, which only the planner knows");
      } else if (n.Find("object_world") != nullptr) {
        if (object_at && place && grasp)
          st.place_gripper_world = DerivedContactTarget(*place, st.rotate_deg, *grasp, *object_at);
      } else {
        s.Problem("place_gripper_world",
                  "missing: where the contact point goes (or object_world, the footprint centre "
                  "believed at the grasp, with place_world)");
      }
      if (auto action = s.String("action", false)) {
        if (*action != "pick_and_place") s.Problem("action", "only \"pick_and_place\" is known");
      }
      if (auto object = s.String("object", false)) st.object = *object;
      if (auto target = s.String("target", false)) st.target = *target;
      if (auto cls = s.String("class", false)) {
        st.cls = ClassFromName(*cls);
        if (st.cls == ObjectClass::kNone) {
          try {
            st.cls = RegisterClass(*cls);  // a user's class
          } catch (const InputError&) {
            // Informational: a step's class is never checked against anything.
          }
        }
      }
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
