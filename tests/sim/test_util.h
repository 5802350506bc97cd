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
/// From a temporary (`Find(w.State(), ...)`) the state is returned by value: a reference into
/// the vector would dangle.
inline BodyState Find(std::vector<BodyState>&& states, const std::string& name) {
  return Find(static_cast<const std::vector<BodyState>&>(states), name);
}

}  // namespace simip::sim
