// RunTrain and the evaluations: through the torch plugin's table (plugin.h).
#include "app/learned/plugin.h"

#include "core/plugin.h"

extern "C" __attribute__((weak)) const simip::app::learned::AppPlugin* simip_torch_app_plugin();

namespace simip::app {
namespace {

const learned::AppPlugin& Plugin() {
  using Entry = const learned::AppPlugin* (*)();
  static const learned::AppPlugin* table = [] {
    Entry entry = simip_torch_app_plugin;
    if (!entry) entry = reinterpret_cast<Entry>(TorchPluginSymbol("simip_torch_app_plugin"));
    return entry();
  }();
  return *table;
}

}  // namespace

int RunTrain(const TrainArgs& args) { return Plugin().train(args); }
int RunEval(const EvalArgs& args) { return Plugin().eval(args); }
int RunEvalIpm(const EvalArgs& args) { return Plugin().eval_ipm(args); }
int RunEvalCompletion(const EvalArgs& args) { return Plugin().eval_completion(args); }

}  // namespace simip::app
