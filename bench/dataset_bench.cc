// Dataset generation benchmarks. Run: build/bench/dataset_bench
// Whole-system rates (captures/s with --jobs) come from `simip generate`, which prints them.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "sim/dataset/coco.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::sim {
namespace {

View FullView() {
  const auto& cat = AssetCatalogue::Default();
  RandomSceneOptions o;
  o.min_objects = 8;
  World w(RandomScene(11, cat, o), cat);
  w.Settle();
  Renderer r(cat);
  return CaptureState(w.State(), cat, r, CameraRig::Default(), false).views[0];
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

/// PNG of the RGB image by zlib level: the main cost of a capture.
void BM_EncodeRgbPng(benchmark::State& state) {
  const View v = FullView();
  std::vector<uchar> buf;
  for (auto _ : state) {
    cv::imencode(".png", v.rgb, buf,
                 {cv::IMWRITE_PNG_COMPRESSION, static_cast<int>(state.range(0))});
  }
  state.counters["bytes"] = static_cast<double>(buf.size());
}
BENCHMARK(BM_EncodeRgbPng)->Arg(1)->Arg(3)->Arg(6)->Unit(benchmark::kMillisecond);

/// One process (--jobs 1), full resolution: episodes of 6 captures, everything written.
void BM_GenerateOneProcess(benchmark::State& state) {
  const std::string dir = std::filesystem::temp_directory_path().string() + "/simip_dataset_bench";
  int captures = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    GenerateOptions o;
    o.out = dir;
    o.quiet = true;
    o.spec.captures = 12;
    o.spec.seed = 1;
    o.spec.all_cameras = state.range(0) != 0;
    GenerateDataset(o);
    captures += o.spec.captures;
  }
  std::filesystem::remove_all(dir);
  state.counters["captures_per_s"] = benchmark::Counter(captures, benchmark::Counter::kIsRate);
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
