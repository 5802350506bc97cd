#include "loop/expect.h"

#include <cstdio>
#include <sstream>

namespace simip::loop {
namespace {

const sim::ObjectVerdict* Final(const RunResult& run, const std::string& name) {
  for (const auto& r : run.final_state) {
    if (r.state.name == name) return &r.verdict;
  }
  return nullptr;
}

}  // namespace

ExpectVerdict CheckExpect(const sim::ExpectSpec& e, const RunResult& run, bool enforce_time) {
  std::ostringstream why;
  const std::string status = planner::PlanStatusName(run.plan.status);
  if (e.plan_status && *e.plan_status != status) {
    why << "plan_status " << status << " (expected " << *e.plan_status << "); ";
  }
  const int n = static_cast<int>(run.steps.size());
  if (e.max_steps && n > *e.max_steps) why << n << " steps (expected ≤ " << *e.max_steps << "); ";
  if (e.min_steps && n < *e.min_steps) why << n << " steps (expected ≥ " << *e.min_steps << "); ";
  ExpectVerdict v;
  if (e.max_plan_ms && run.plan_ms > *e.max_plan_ms) {
    v.over_time = true;
    if (enforce_time) {
      char b[96];
      std::snprintf(b, sizeof b, "plan took %.0f ms (budget %.0f ms); ", run.plan_ms,
                    *e.max_plan_ms);
      why << b;
    }
  }
  if (e.known_failure) {
    // Known to fail this way: holds while it does; loud when fixed or failing otherwise.
    const std::string& k = *e.known_failure;
    const bool same = run.failure_class == k || run.failure_class.rfind(k + ":", 0) == 0;
    if (run.executed_success) {
      why << "now passes: remove known_failure \"" << k << "\"; ";
    } else if (!same) {
      why << "fails as " << run.failure_class << " (known failure " << k << "); ";
    }
  } else {
    if (e.executed_success && *e.executed_success != run.executed_success) {
      why << "executed_success " << (run.executed_success ? "true" : "false") << " (expected "
          << (*e.executed_success ? "true" : "false") << ", failure " << run.failure_class << "); ";
    }
    if (e.objects_packed_min && run.objects_packed < *e.objects_packed_min) {
      why << run.objects_packed << " objects packed (expected ≥ " << *e.objects_packed_min << "); ";
    }
    for (const std::string& name : e.objects_packed_names) {
      const sim::ObjectVerdict* o = Final(run, name);
      if (!o || !o->packed) {
        why << name << " not packed (" << (o ? o->why : "not found") << "); ";
      }
    }
    for (const auto& [name, want] : e.placements) {
      const sim::ObjectVerdict* o = Final(run, name);
      if (!o) {
        why << name << " not found; ";
        continue;
      }
      bool ok = false;
      if (want == "upright") {
        ok =
            o->at_rest && o->kind != "off_table" && o->tilt_deg <= sim::JudgeOptions{}.max_tilt_deg;
      } else if (want == "on table") {
        ok = o->kind == "table";
      } else {
        ok = (o->kind == "compartment" || o->kind == "container") && o->where == want.substr(3);
      }
      if (!ok) {
        char tilt[32];
        std::snprintf(tilt, sizeof tilt, "%.1f", o->tilt_deg);
        why << name << " is " << o->kind << (o->where.empty() ? "" : " " + o->where) << ", tilt "
            << tilt << "° (expected " << want << "); ";
      }
    }
  }
  v.why = why.str();
  if (v.why.size() >= 2) v.why.resize(v.why.size() - 2);
  v.ok = v.why.empty();
  return v;
}

}  // namespace simip::loop
