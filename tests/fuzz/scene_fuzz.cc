// libFuzzer target: ParseScene must turn any bytes into a SceneSpec or one InputError. Any
// other exception, crash, leak or undefined behaviour is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/errors.h"
#include "sim/spec/scene_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const simip::sim::AssetCatalogue& catalogue = simip::sim::AssetCatalogue::Default();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const simip::sim::SceneSpec scene = simip::sim::ParseScene(text, "fuzz.json", catalogue);
    // A valid scene must survive the round trip and the estimate as well.
    const std::string dumped = simip::sim::SceneToJson(scene).dump();
    simip::sim::ParseScene(dumped, "fuzz-roundtrip.json", catalogue);
    simip::sim::EstimatePackable(scene, catalogue);
    scene.PlacementOrder();
  } catch (const simip::InputError&) {
  }
  return 0;
}
