#include "planner/learned/plugin.h"

#include "core/plugin.h"

// Weak: null unless this program links plugin_entry.cc itself.
extern "C" __attribute__((weak)) const simip::planner::learned::PlannerPlugin*
simip_torch_planner_plugin();

namespace simip::planner::learned {

const PlannerPlugin& Plugin() {
  using Entry = const PlannerPlugin* (*)();
  static const PlannerPlugin* table = [] {
    Entry entry = simip_torch_planner_plugin;
    if (!entry) entry = reinterpret_cast<Entry>(TorchPluginSymbol("simip_torch_planner_plugin"));
    return entry();
  }();
  return *table;
}

}  // namespace simip::planner::learned
