// simip — the command-line entry point. Only this file parses command lines.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "app/commands.h"
#include "app/runtime.h"
#include "core/errors.h"

namespace {

using simip::app::CommonOptions;

void AddCommon(CLI::App* cmd, CommonOptions& o, const std::string& default_out) {
  o.out = default_out;
  cmd->add_option("--out", o.out, "output directory")->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd->add_flag("--quiet", o.quiet, "no progress output");
  cmd->add_option("--assets", o.assets, "asset directory (default: the bundled assets/)");
}

}  // namespace

int main(int argc, char** argv) {
  simip::app::ConfigureRuntime();
  CLI::App app{"simip — a physics-backed testbed for image-based task planning"};
  app.require_subcommand(1);

  simip::app::RenderArgs render;
  auto* c_render = app.add_subcommand("render", "settle a scene and render every camera");
  AddCommon(c_render, render.common, "out/render");
  c_render->add_option("SCENE", render.scene, "scene file (simip-scene/1)");
  c_render->add_flag("--random-scene", render.random_scene, "draw a random scene from --seed");
  c_render->add_flag("--top-only", render.top_only, "render the top camera only");
  c_render->add_flag("--randomize-appearance", render.randomize_appearance,
                     "table colour and light drawn from --seed");
  c_render->add_option("--scale", render.scale, "resolution scale (1 = 1024x768)")
      ->check(CLI::Range(0.125, 2.0));

  simip::app::SelfcheckArgs selfcheck;
  auto* c_self = app.add_subcommand("selfcheck", "headless rendering self-test");
  AddCommon(c_self, selfcheck.common, "");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }

  try {
    if (*c_render) return simip::app::RunRender(render);
    if (*c_self) return simip::app::RunSelfcheck(selfcheck);
  } catch (const simip::InputError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "error: %s\n", p.ToString().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
