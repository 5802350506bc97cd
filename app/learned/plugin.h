#pragma once

// The commands that train and evaluate the networks live in the torch plugin (core/plugin.h)
// with the networks themselves: `simip train` and `simip eval` load it, no other command does.
// This header and plugin.cc are torch-free; plugin_entry.cc (in the plugin) fills the table.

#include "app/commands.h"

namespace simip::app::learned {

struct AppPlugin {
  int (*train)(const TrainArgs& args);
  int (*eval)(const EvalArgs& args);
  int (*eval_ipm)(const EvalArgs& args);
  int (*eval_completion)(const EvalArgs& args);
};

/// The plugin's implementations (their own names: the program's RunTrain and the others
/// forward to them through the table).
int TrainNetworks(const TrainArgs& args);
int EvalPerception(const EvalArgs& args);
int EvalIpm(const EvalArgs& args);
int EvalCompletion(const EvalArgs& args);

}  // namespace simip::app::learned

extern "C" {
/// The plugin's entry point (plugin_entry.cc).
const simip::app::learned::AppPlugin* simip_torch_app_plugin();
}
