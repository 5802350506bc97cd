#pragma once

#include <string>

#include "loop/closed_loop.h"
#include "sim/spec/scene_spec.h"

namespace simip::loop {

/// Whether a run meets a scene's `expect` block (already resolved for the method, see
/// ExpectSpec::For). Placements and packed objects are judged from the run's recorded final
/// physical state.
struct ExpectVerdict {
  bool ok = true;
  std::string why;         ///< "" when ok; else every failed expectation, "; "-separated
  bool over_time = false;  ///< plan time above max_plan_ms (a failure only when enforced)
};
ExpectVerdict CheckExpect(const sim::ExpectSpec& expect, const RunResult& run,
                          bool enforce_time = false);

}  // namespace simip::loop
