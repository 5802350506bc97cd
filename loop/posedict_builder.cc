#include "loop/posedict_builder.h"

#include <stdexcept>

#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::loop {

planner::PoseDictionary BuildPoseDictionary(const sim::AssetCatalogue& catalogue,
                                            sim::Renderer& renderer, double scale) {
  planner::PoseDictionary dict;
  const CameraRig rig = CameraRig::Default(scale);
  for (const std::string& name : catalogue.ObjectNames()) {
    const sim::AssetDef& a = catalogue.Get(name);
    for (bool vertical : {false, true}) {
      if (vertical && !a.has_vertical) continue;
      // The box sits at the far +y edge; the object alone near the image centre.
      sim::SceneSpec scene;
      scene.box.asset = catalogue.BoxNames().front();
      scene.box.y = 0.2;
      sim::ObjectSpec o;
      o.name = o.asset = name;
      o.x = 0.0;
      o.y = -0.16;
      o.vertical = vertical;
      scene.objects.push_back(o);
      sim::World world(scene, catalogue);
      world.Settle();
      const sim::Capture c = sim::CaptureState(world.State(), catalogue, renderer, rig, false);
      const ObjectLabel* label = c.labels.FindByName(name);
      if (!label ||
          !dict.AddObservation(c.views[0], label->id, label->name, label->cls, label->vertical)) {
        throw std::runtime_error("pose dictionary: " + name + " not seen unoccluded");
      }
    }
  }
  return dict;
}

}  // namespace simip::loop
