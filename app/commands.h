#pragma once

#include <string>

#include "app/cli_common.h"

namespace simip::app {

struct RenderArgs {
  CommonOptions common;
  std::string scene;
  bool random_scene = false;
  bool top_only = false;
  bool randomize_appearance = false;
  double scale = 1.0;
};
/// `simip render`: settle, render every camera, write images and labels.json. Returns the
/// exit status.
int RunRender(const RenderArgs& args);

struct SelfcheckArgs {
  CommonOptions common;
};
int RunSelfcheck(const SelfcheckArgs& args);

}  // namespace simip::app
