// The app's table of the torch plugin (plugin.h).
#include "app/learned/plugin.h"

namespace simip::app::learned {
namespace {

constexpr AppPlugin kTable{TrainNetworks, EvalPerception, EvalIpm, EvalCompletion};

}  // namespace
}  // namespace simip::app::learned

extern "C" const simip::app::learned::AppPlugin* simip_torch_app_plugin() {
  return &simip::app::learned::kTable;
}
