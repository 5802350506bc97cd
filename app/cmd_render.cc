#include <algorithm>
#include <cstdio>

#include "app/commands.h"
#include "core/errors.h"
#include "core/io.h"
#include "core/rng.h"
#include "loop/bench.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"
#include "sim/spec/distractors.h"

namespace simip::app {

int RunRender(const RenderArgs& args) {
  // --randomize: the kinds generate draws per capture that apply to one render.
  sim::Randomize r = ParseRenderRandomize(args.randomize, args.textures, true);
  if (args.randomize_appearance) r.lighting = r.table = true;
  sim::RenderFlags flags;
  sim::ParseChannels(args.channels, &flags);
  sim::AssetCatalogue catalogue = Catalogue(args.common);
  sim::SceneSpec scene = SceneFromArgs(args.common, args.scene, args.random_scene);
  if (r.distractors) {
    const std::vector<std::string> pool = sim::DistractorPool(catalogue);
    Rng rng(Rng::Derive(args.common.seed, 0xD157));
    sim::AddDistractors(scene, catalogue, pool, 1 + static_cast<int>(rng.Below(4)), rng);
  }
  sim::World world(scene, catalogue);
  const sim::SettleResult settle = world.Settle();
  const auto states = world.State();
  sim::Renderer renderer(catalogue);
  const CameraRig rig = CameraRig::Default(args.scale);
  const sim::Appearance appearance = r.AppearanceOf(args.common.seed);
  const sim::Look look = r.LookOf(states, args.shadows == "on", args.common.seed,
                                  sim::TextureSet::FromArg(args.textures));
  sim::Capture capture =
      sim::CaptureState(states, catalogue, renderer, rig, !args.top_only, appearance, flags, look);
  if (look.on) {
    for (View& v : capture.views) {
      sim::ApplyOptics(look, v.rgb);
      sim::ApplyJpeg(look, v.rgb);
    }
    WriteJsonAtomic(args.common.out + "/look.json", look.ToJson());
  }
  sim::WriteCapture(args.common.out, capture);
  if (!args.top_only) sim::WriteIpm(args.common.out, capture);
  if ((args.random_scene || loop::ParseBenchSceneId(args.scene)) && !r.distractors) {
    WriteJsonAtomic(args.common.out + "/scene.json", sim::SceneToJson(scene));
  }
  if (!args.common.quiet) {
    std::printf("settled in %d steps%s; %zu views written to %s/\n", settle.steps,
                settle.settled ? "" : " (not fully settled)", capture.views.size(),
                args.common.out.c_str());
  }
  return 0;
}

int RunSelfcheck(const SelfcheckArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  sim::Renderer renderer(catalogue);
  std::printf("GL: %s\n", renderer.GlInfo().c_str());
  // A frame with one known object: the plate at the table centre must cover the centre pixel.
  sim::SceneSpec scene;
  scene.box.asset = catalogue.BoxNames().front();
  scene.box.x = -0.25;
  sim::ObjectSpec plate;
  plate.name = plate.asset = "blue_plate";
  plate.x = 0.22;
  scene.objects.push_back(plate);
  sim::World world(scene, catalogue);
  world.Settle();
  const CameraRig rig = CameraRig::Default();
  const sim::Capture capture = sim::CaptureState(world.State(), catalogue, renderer, rig, true);
  const View& top = capture.views[0];
  const auto p = top.camera.Project(Eigen::Vector3d(0.22, 0, 0.016));
  const int id = top.instance.at<uint16_t>(static_cast<int>(p->y()), static_cast<int>(p->x()));
  const bool ok = id == 2 && cv::countNonZero(top.instance == 1) > 1000;
  if (!args.common.out.empty()) {
    sim::WriteCapture(args.common.out, capture);
    std::printf("test frame: %s/top/rgb.png\n", args.common.out.c_str());
  }
  std::printf("selfcheck: %s (plate id at its centre pixel: %d, %zu triangles)\n",
              ok ? "ok" : "FAILED", id, renderer.triangles());
  return ok ? 0 : 1;
}

}  // namespace simip::app
