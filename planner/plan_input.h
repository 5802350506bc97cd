#pragma once

#include <string>

#include "core/json_doc.h"
#include "planner/search.h"

namespace simip::planner {

/// A plan written by anyone: the subset of plan.json the executor needs (docs/outputs.md,
/// "A plan from elsewhere"). `steps[]` each with `grasp_world` and `place_world` ([x, y, z],
/// world metres), optional `rotate_deg` (CCW from above, relative to the object's heading;
/// default 0), `flip` (default false), `object` (a name: the judge then checks the gripper took
/// it) and `target` (free text, reported only). An optional `status` (default "solved"). The
/// other keys simip's own plan.json carries are accepted and ignored; any other key is an error.
/// Throws InputError with file:line for every problem. The plan has no imagined scenes.
Plan PlanFromJson(const JsonNode& root, const std::string& file);

/// PlanFromJson of a file (LoadJsonFile's errors for a missing or malformed one).
Plan LoadPlanFile(const std::string& path);

}  // namespace simip::planner
