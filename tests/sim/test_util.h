#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "sim/physics/world.h"

namespace simip::sim {

/// The state of `name`; a missing body fails the test with an exception, not a crash.
inline const BodyState& Find(const std::vector<BodyState>& states, const std::string& name) {
  const BodyState* b = FindBody(states, name);
  if (!b) throw std::out_of_range(name);
  return *b;
}

}  // namespace simip::sim
