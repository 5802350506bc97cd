#include <cstdio>

#include "app/commands.h"
#include "core/errors.h"
#include "core/io.h"
#include "loop/bench.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/renderer.h"

namespace simip::app {

int RunRender(const RenderArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  const sim::SceneSpec scene = SceneFromArgs(args.common, args.scene, args.random_scene);
  sim::World world(scene, catalogue);
  const sim::SettleResult settle = world.Settle();
  const auto states = world.State();
  sim::Renderer renderer(catalogue);
  const CameraRig rig = CameraRig::Default(args.scale);
  // --randomize: the kinds generate draws per capture that apply to one render.
  bool lighting = args.randomize_appearance, table = args.randomize_appearance;
  for (const std::string& item : SplitList(args.randomize)) {
    if (item == "lighting" || item == "all") lighting = true;
    if (item == "table" || item == "all") table = true;
    if (item == "camera" || item == "noise") {
      throw InputError("--randomize", 0, "",
                       "'" + item +
                           "' is generate's (it records the draw per capture); render draws "
                           "lighting and table");
    }
    if (item != "lighting" && item != "table" && item != "all" && item != "camera" &&
        item != "noise" && !item.empty()) {
      throw InputError("--randomize", 0, "", "unknown '" + item + "' (lighting, table, all)");
    }
  }
  const sim::Appearance drawn = sim::Appearance::Random(args.common.seed);
  sim::Appearance appearance;
  if (lighting) {
    appearance.light_dir_W = drawn.light_dir_W;
    appearance.ambient = drawn.ambient;
    appearance.diffuse = drawn.diffuse;
  }
  if (table) appearance.table_color = drawn.table_color;
  const sim::Capture capture =
      sim::CaptureState(states, catalogue, renderer, rig, !args.top_only, appearance);
  sim::WriteCapture(args.common.out, capture);
  if (!args.top_only) sim::WriteIpm(args.common.out, capture);
  if (args.random_scene || loop::ParseBenchSceneId(args.scene)) {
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
