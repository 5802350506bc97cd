// The learned networks on renders (libtorch; the thread count is each benchmark's first
// argument, one as in the bench workers). Run: build/bench/learned_bench
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "loop/bench.h"
#include "loop/closed_loop.h"
#include "planner/learned/completion.h"
#include "planner/learned/detector.h"
#include "planner/model_depth.h"
#include "planner/perception_factory.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"
#include "sim/spec/scene_spec.h"

namespace simip {
namespace {

const std::string kModels = std::string(SIMIP_SOURCE_DIR) + "/models/learned";

// tests/data/completion/stacks.json (a cup in a bowl, an apple in a cup) at 1024×768.
struct Stacks {
  cv::Mat bgr, instance;
  int box_id = 0;
  std::vector<cv::Mat> visible, hidden;  // per object others hide part of
};

const Stacks& Rendered() {
  static const Stacks s = [] {
    const auto& catalogue = sim::AssetCatalogue::Default();
    sim::World world(
        sim::LoadScene(std::string(SIMIP_SOURCE_DIR) + "/tests/data/completion/stacks.json",
                       catalogue),
        catalogue);
    world.Settle();
    sim::Renderer renderer(catalogue);
    const sim::Capture cap =
        sim::CaptureState(world.State(), catalogue, renderer, CameraRig::Default(1.0), false);
    Stacks r;
    r.bgr = cap.views[0].rgb;
    r.instance = cap.views[0].instance;
    for (const auto& st : world.State())
      if (st.is_box) r.box_id = st.id;
    for (const auto& [id, amodal] : cap.views[0].amodal) {
      if (id == r.box_id) continue;
      const cv::Mat visible = r.instance == id;
      const cv::Mat hidden = (amodal != 0) & ~visible;
      if (cv::countNonZero(hidden) < 100) continue;
      r.visible.push_back(visible);
      r.hidden.push_back(hidden);
    }
    return r;
  }();
  return s;
}

// Completion of every occluded object of the scene: PCNet-M with order recovery over all
// touching pairs, then PCNet-C and the segmenter again per object. Time per occluded object =
// 1 / items_per_second.
void BM_CompletionPerOccludedObject(benchmark::State& state) {
  planner::learned::SetTorchThreads(static_cast<int>(state.range(0)));
  const Stacks& s = Rendered();
  const planner::learned::LearnedCompleter completer(kModels);
  for (auto _ : state) {
    benchmark::DoNotOptimize(completer.Amodal(s.bgr, s.instance, s.box_id));
    for (size_t k = 0; k < s.visible.size(); ++k) {
      const cv::Rect box = cv::boundingRect(s.visible[k] | s.hidden[k]);
      planner::Appearance a;
      a.mask = (s.visible[k] | s.hidden[k])(box);
      a.rgb = s.bgr(box).clone();
      a.affordance = cv::Mat::zeros(box.size(), CV_8UC1);
      completer.Fill(s.bgr, box, ObjectClass::kCup, s.visible[k](box), s.hidden[k](box), a);
      benchmark::DoNotOptimize(a.rgb.data);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(s.visible.size()));
  state.counters["occluded"] = static_cast<double>(s.visible.size());
}
BENCHMARK(BM_CompletionPerOccludedObject)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The first scenes of the `paper` set (seed 1), top view at 1024×768, as the bench renders them.
const std::vector<sim::Capture>& PaperCaptures() {
  static const std::vector<sim::Capture> caps = [] {
    const auto& catalogue = sim::AssetCatalogue::Default();
    sim::Renderer renderer(catalogue);
    std::vector<sim::Capture> out;
    for (int g = 0; g < 6; ++g) {
      sim::World world(loop::BenchScene(1, g, catalogue, "paper"), catalogue);
      world.Settle();
      out.push_back(
          sim::CaptureState(world.State(), catalogue, renderer, CameraRig::Default(1.0), false));
    }
    return out;
  }();
  return caps;
}

const planner::PoseDictionary& Dictionary() {
  static const planner::PoseDictionary d =
      planner::PoseDictionary::Load(std::string(SIMIP_SOURCE_DIR) + "/models/posedict");
  return d;
}

// What `plan` and `bench` pay to perceive one scene with --perception ARG(1) (0 learned, RGB
// only; 1 learned-rgbd) on ARG(0) torch threads: detector, segmenters, 3-D from the dictionary
// (RGB only), learned completion and the layers. Time per scene = 1 / items_per_second.
void BM_LearnedPerception(benchmark::State& state) {
  planner::learned::SetTorchThreads(static_cast<int>(state.range(0)));
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const char* name = state.range(1) ? "learned-rgbd" : "learned";
  planner::PerceptionOptions options;
  options.dictionary = &Dictionary();
  const auto perception = planner::MakePerception(name, options, kModels);
  const auto& caps = PaperCaptures();
  const auto observe = [&](size_t k) {
    const sim::Capture& c = caps[k % caps.size()];
    return planner::Observe(c.views[0], perception->channels(), loop::IdentityFromLabels(c.labels));
  };
  benchmark::DoNotOptimize(perception->Parse(observe(0)));  // warm-up: first torch calls
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(perception->Parse(observe(k++)));
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(name);
}
BENCHMARK(BM_LearnedPerception)
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// DepthFromModels alone (what RGB-only perception adds to find the 3-D shape), on the
// renderer's label maps of the same scenes; the objects' fits on ARG threads.
void BM_DepthFromModels(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto& caps = PaperCaptures();
  const planner::PoseDictionary& dictionary = Dictionary();
  size_t k = 0;
  for (auto _ : state) {
    const sim::Capture& c = caps[k++ % caps.size()];
    planner::LabelMaps maps;
    maps.instance = c.views[0].instance;
    maps.class_id = c.views[0].class_id;
    maps.affordance = c.views[0].affordance;
    maps.identity = loop::IdentityFromLabels(c.labels);
    benchmark::DoNotOptimize(planner::DepthFromModels(maps, c.views[0].camera, dictionary, nullptr,
                                                      static_cast<int>(state.range(0))));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DepthFromModels)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace simip
