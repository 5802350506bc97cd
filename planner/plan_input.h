#pragma once

#include <string>

#include "core/json_doc.h"
#include "planner/search.h"

namespace simip::planner {

/// A plan written by anyone: the subset of plan.json the executor needs (docs/protocol.md).
/// `steps[]` each with `grasp_world` (the contact point) and `place_gripper_world` (where it
/// goes), both [x, y, z] world metres; or, instead of the latter and without a flip,
/// `object_world` (the footprint centre believed at the grasp) with `place_world`, from which
/// the target is DerivedContactTarget. Optional `rotate_deg` (the wrist's turn, CCW from above;
/// default 0), `flip` with its `flip_axis` [x, y, 0], `release_height_m` (default
/// kDefaultReleaseHeightM), `object` (a name: the judge then checks the gripper took it),
/// `target` (reported only), and `format` (kPlanFormat if given). An optional `status` (default
/// "solved"). The other keys simip's own plan.json carries are accepted and ignored; any other
/// key is an error. Throws InputError with file:line for every problem. The plan has no
/// imagined scenes.
Plan PlanFromJson(const JsonNode& root, const std::string& file);

/// PlanFromJson of a file (LoadJsonFile's errors for a missing or malformed one).
Plan LoadPlanFile(const std::string& path);

}  // namespace simip::planner
