// The learned networks on a render (libtorch, one thread as in the bench workers). Run:
// build/bench/learned_bench
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "planner/learned/completion.h"
#include "planner/learned/detector.h"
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

}  // namespace
}  // namespace simip
