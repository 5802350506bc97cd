// Renderer and physics micro benchmarks. Run: build/bench/render_bench
#include <benchmark/benchmark.h>

#include <cstdio>

#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/ipm.h"
#include "sim/render/renderer.h"

namespace simip::sim {
namespace {

constexpr uint64_t kSeed = 11;

/// A random scene with all eight objects plus the box (the "full 11-object scene" of the
/// issue has 8 objects + 1 box on the table; the other two boxes are alternatives).
SceneSpec FullScene(uint64_t seed) {
  RandomSceneOptions o;
  o.min_objects = 8;
  o.max_objects = 8;
  return RandomScene(seed, AssetCatalogue::Default(), o);
}

std::vector<BodyState> Settled(uint64_t seed) {
  World w(FullScene(seed), AssetCatalogue::Default());
  w.Settle();
  return w.State();
}

void BM_RenderTop(benchmark::State& state) {
  const auto& cat = AssetCatalogue::Default();
  Renderer r(cat);
  r.SetScene(DrawablesFromState(Settled(kSeed)));
  const Camera cam = CameraRig::Default(state.range(0) / 1024.0).top;
  RenderFlags flags;
  flags.amodal = state.range(1) != 0;
  r.Render(cam, flags);  // warm-up: shader compile, FBO allocation
  for (auto _ : state) benchmark::DoNotOptimize(r.Render(cam, flags));
  state.counters["triangles"] = static_cast<double>(r.triangles());
  state.SetLabel("seed " + std::to_string(kSeed));
}
BENCHMARK(BM_RenderTop)
    ->ArgsProduct({{512, 1024}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The top view 1024×768 with every label and the amodal masks in the dataset look: 0 shadows
/// alone, 1 shadows and textures (table, box, objects), 2 those with materials, 3 the look's
/// per-pixel lighting alone (no shadows, no textures). Per frame the
/// scene is set again (as generate does per capture), so the shadow map is redrawn each time.
void BM_RenderTopLook(benchmark::State& state) {
  const auto& cat = AssetCatalogue::Default();
  Renderer r(cat);
  const auto states = Settled(kSeed);
  std::vector<int> ids;
  int box = 0;
  for (const BodyState& s : states) {
    ids.push_back(s.id);
    if (s.is_box) box = s.id;
  }
  LookKinds kinds;
  kinds.textures = state.range(0) >= 1;
  kinds.materials = state.range(0) >= 2;
  Look base;
  base.shadows = state.range(0) <= 2;
  kinds.textures = kinds.textures && state.range(0) <= 2;
  const Look look = DrawLook(kinds, base, 3, TextureSet(), ids, box);
  const Camera cam = CameraRig::Default().top;
  r.SetScene(DrawablesFromState(states), {}, look);
  r.Render(cam);  // warm-up: shader compile, texture upload
  for (auto _ : state) {
    r.SetScene(DrawablesFromState(states), {}, look);
    benchmark::DoNotOptimize(r.Render(cam));
  }
  state.SetLabel(state.range(0) == 0   ? "shadows"
                 : state.range(0) == 1 ? "shadows, textures"
                 : state.range(0) == 2 ? "shadows, textures, materials"
                                       : "per-pixel lighting alone");
}
BENCHMARK(BM_RenderTopLook)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderAllFive(benchmark::State& state) {
  const auto& cat = AssetCatalogue::Default();
  Renderer r(cat);
  const auto states = Settled(kSeed);
  const CameraRig rig = CameraRig::Default();
  CaptureState(states, cat, r, rig, true);
  for (auto _ : state) benchmark::DoNotOptimize(CaptureState(states, cat, r, rig, true));
  state.SetLabel("seed " + std::to_string(kSeed));
}
BENCHMARK(BM_RenderAllFive)->Unit(benchmark::kMillisecond)->UseRealTime();

// The four side views of the settled seed-kSeed scene from the default rig.
std::vector<View> SideViews() {
  const auto& cat = AssetCatalogue::Default();
  Renderer r(cat);
  const Capture c = CaptureState(Settled(kSeed), cat, r, CameraRig::Default(), true);
  return std::vector<View>(c.views.begin() + 1, c.views.end());
}

void BM_InversePerspective(benchmark::State& state) {
  const CameraRig rig = CameraRig::Default();
  const std::vector<View> sides = SideViews();
  for (auto _ : state) benchmark::DoNotOptimize(InversePerspectiveTopView(sides, rig.top));
  state.SetLabel("seed " + std::to_string(kSeed));
}
BENCHMARK(BM_InversePerspective)->Unit(benchmark::kMillisecond)->UseRealTime();

// The per-frame cost with the camera-only work done once (what `simip render` and dataset
// generation pay per capture on a fixed rig): four 1024×768 views warped and fused.
void BM_IpmMap(benchmark::State& state) {
  const std::vector<View> sides = SideViews();
  const IpmMapper mapper(CamerasOf(sides), CameraRig::Default().top);
  for (auto _ : state) benchmark::DoNotOptimize(mapper.Map(sides));
  state.SetLabel("seed " + std::to_string(kSeed));
}
BENCHMARK(BM_IpmMap)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DropAndSettle(benchmark::State& state) {
  const auto& cat = AssetCatalogue::Default();
  uint64_t seed = kSeed;
  int steps = 0, scenes = 0;
  for (auto _ : state) {
    World w(FullScene(seed++), cat);
    steps += w.Settle().steps;
    ++scenes;
  }
  state.counters["steps_per_scene"] = static_cast<double>(steps) / scenes;
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.SetLabel("seeds from " + std::to_string(kSeed));
}
BENCHMARK(BM_DropAndSettle)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);

}  // namespace
}  // namespace simip::sim
