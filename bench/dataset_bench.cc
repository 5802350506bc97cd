// Dataset generation benchmarks. Run: build/bench/dataset_bench
// Whole-system rates (captures/s with --jobs) come from `simip generate`, which prints them.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/png_writer.h"
#include "sim/dataset/coco.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/render/look.h"

namespace simip::sim {
namespace {

/// Generates `o` into a temporary folder once per iteration; reports captures per second.
void TimeGenerate(benchmark::State& state, GenerateOptions o, const std::string& folder) {
  o.out = std::filesystem::temp_directory_path().string() + "/" + folder;
  o.quiet = true;
  int captures = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(o.out);
    GenerateDataset(o);
    captures += o.spec.captures;
  }
  std::filesystem::remove_all(o.out);
  state.counters["captures_per_s"] = benchmark::Counter(captures, benchmark::Counter::kIsRate);
}

/// Two worker processes (--jobs 2, this machine's cores), top camera with labels, 400 captures
/// (67 scenes of 6; a process's one-off costs — start-up, shader compilation, the procedural
/// textures — are spread as over a dataset): the flat look, shadows and textures, and every
/// kind of the look. First in
/// the file: generate forks its workers, which must happen before this process renders.
void BM_GenerateTwoJobs(benchmark::State& state) {
  GenerateOptions o;
  o.jobs = 2;
  o.spec.captures = 400;
  o.spec.seed = 1;
  if (state.range(0) == 1) o.spec.randomize = Randomize::Parse("shadows,textures");
  if (state.range(0) == 2) {
    o.spec.randomize = Randomize::Parse("textures,materials,shadows,background,blur,exposure,jpeg");
  }
  TimeGenerate(state, o, "simip_look_bench");
  state.SetLabel(state.range(0) == 0   ? "flat look"
                 : state.range(0) == 1 ? "shadows and textures"
                                       : "every kind of the look");
}
BENCHMARK(BM_GenerateTwoJobs)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1);

/// A settled scene of 8 or more objects in the top view: the flat look, or (`look`) shadows and
/// textures as generate --randomize shadows,textures draws them.
View FullView(bool look = false) {
  const auto& cat = AssetCatalogue::Default();
  RandomSceneOptions o;
  o.min_objects = 8;
  World w(RandomScene(11, cat, o), cat);
  w.Settle();
  Renderer r(cat);
  if (!look) return CaptureState(w.State(), cat, r, CameraRig::Default(), false).views[0];
  std::vector<int> ids;
  int box = 0;
  for (const BodyState& s : w.State()) {
    ids.push_back(s.id);
    if (s.is_box) box = s.id;
  }
  LookKinds kinds;
  kinds.textures = true;
  Look base;
  base.shadows = true;
  r.SetScene(DrawablesFromState(w.State()), {}, DrawLook(kinds, base, 3, TextureSet(), ids, box));
  View v;
  v.rgb = r.Render(CameraRig::Default().top).rgb;
  return v;
}

void BM_RlesByValue(benchmark::State& state) {
  const View v = FullView();
  for (auto _ : state) benchmark::DoNotOptimize(RlesByValue(v.instance));
}
BENCHMARK(BM_RlesByValue)->Unit(benchmark::kMillisecond);

void BM_AffordanceRles(benchmark::State& state) {
  const View v = FullView();
  for (auto _ : state) benchmark::DoNotOptimize(AffordanceRles(v.instance, v.affordance));
}
BENCHMARK(BM_AffordanceRles)->Unit(benchmark::kMillisecond);

/// A PNG by encoder: -2 simip's fast path (EncodePngFast: the sub filter, libdeflate level 1),
/// -1 OpenCV's fast path (no level given: the sub filter, zlib level 1, run-length matching),
/// 1-9 libpng choosing a filter per row at that zlib level.
void EncodePng(benchmark::State& state, const cv::Mat& image) {
  const int level = static_cast<int>(state.range(0));
  std::vector<int> params;
  if (level >= 0) params = {cv::IMWRITE_PNG_COMPRESSION, level};
  std::vector<uchar> buf;
  for (auto _ : state) {
    if (level == -2) {
      EncodePngFast(image, buf);
    } else {
      cv::imencode(".png", image, buf, params);
    }
  }
  state.counters["bytes"] = static_cast<double>(buf.size());
}

/// The RGB image, the main cost of a capture: the flat look (range 1 = 0) or shadows and textures.
void BM_EncodeRgbPng(benchmark::State& state) {
  const View v = FullView(state.range(1) != 0);
  EncodePng(state, v.rgb);
  state.SetLabel(state.range(1) ? "shadows and textures" : "flat look");
}
BENCHMARK(BM_EncodeRgbPng)->ArgsProduct({{-2, -1, 1, 3, 6}, {0, 1}})->Unit(benchmark::kMillisecond);

/// The same for the instance image (16-bit, a few values in runs): most of a capture's files.
void BM_EncodeInstancePng(benchmark::State& state) { EncodePng(state, FullView().instance); }
BENCHMARK(BM_EncodeInstancePng)->Arg(-2)->Arg(-1)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

/// One process (--jobs 1), full resolution: episodes of 6 captures, everything written.
void BM_GenerateOneProcess(benchmark::State& state) {
  GenerateOptions o;
  o.spec.captures = 12;
  o.spec.seed = 1;
  o.spec.all_cameras = state.range(0) != 0;
  TimeGenerate(state, o, "simip_dataset_bench");
  state.SetLabel(state.range(0) ? "all five cameras" : "top camera");
}
BENCHMARK(BM_GenerateOneProcess)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(2);

}  // namespace
}  // namespace simip::sim
