#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace simip::sim {

/// Chains of `in` between the objects of a scene: parent[i] is the index of the object i rests
/// in, or negative when it rests on the table or in a compartment. Shared by the packability
/// check and the planner-model estimate.

/// The object at the bottom of i's chain, or -1 on a cycle.
inline int ChainRoot(const std::vector<int>& parent, size_t i) {
  size_t cur = i;
  for (size_t steps = 0; steps <= parent.size(); ++steps) {
    if (parent[cur] < 0) return static_cast<int>(cur);
    cur = static_cast<size_t>(parent[cur]);
  }
  return -1;
}

/// True if j is i or (transitively) in i (and on a cycle).
inline bool InChainOf(const std::vector<int>& parent, size_t j, size_t i) {
  size_t cur = j;
  for (size_t steps = 0; steps <= parent.size(); ++steps) {
    if (cur == i) return true;
    if (parent[cur] < 0) return false;
    cur = static_cast<size_t>(parent[cur]);
  }
  return true;
}

/// True if something rests directly in j.
inline bool HoldsSomething(const std::vector<int>& parent, size_t j) {
  return std::any_of(parent.begin(), parent.end(), [&](int p) { return p == static_cast<int>(j); });
}

}  // namespace simip::sim
