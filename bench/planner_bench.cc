// Planner cost on renders: oracle perception + search, 1024x768, random packable scenes with
// 1–7 objects outside the box. Nothing is written to disk inside the timed region.
// Run: build/bench/planner_bench [--scenes N] [google-benchmark flags]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "core/runtime.h"
#include "loop/bench.h"
#include "loop/metrics.h"
#include "planner/perception.h"
#include "planner/pose_dictionary.h"
#include "planner/search.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip {
namespace {

constexpr uint64_t kSeed = 1;
int g_scenes = 100;

struct Case {
  sim::Capture capture;
  int outside = 0;
};

std::vector<Case>& Cases() {
  static std::vector<Case> cases = [] {
    std::vector<Case> out;
    const auto& cat = sim::AssetCatalogue::Default();
    sim::Renderer renderer(cat);
    for (int i = 0; out.size() < static_cast<size_t>(g_scenes) && i < 20 * g_scenes; ++i) {
      const sim::SceneSpec scene = loop::BenchScene(kSeed, i, cat);
      sim::World world(scene, cat);
      world.Settle();
      const auto states = world.State();
      int outside = 0;
      for (const auto& s : states) outside += !s.is_box && !s.inside_box;
      if (outside < 1 || outside > 7) continue;
      out.push_back(
          {sim::CaptureState(states, cat, renderer, CameraRig::Default(), false), outside});
    }
    return out;
  }();
  return cases;
}

const planner::PoseDictionary& Dict() {
  static const planner::PoseDictionary d =
      planner::PoseDictionary::Load(std::string(SIMIP_SOURCE_DIR) + "/models/posedict");
  return d;
}

planner::Plan PlanCase(const Case& c, planner::SearchMethod method) {
  planner::PerceptionOptions popt;
  popt.dictionary = &Dict();
  const planner::OraclePerception perception(popt);
  planner::PlannerOptions opt;
  opt.method = method;
  opt.seed = kSeed;
  return planner::PlanView(planner::Observe(c.capture.views[0], perception.channels(),
                                            loop::IdentityFromLabels(c.capture.labels)),
                           perception, &Dict(), opt);
}

void BM_Plan(benchmark::State& state) {
  const auto method = static_cast<planner::SearchMethod>(state.range(0));
  auto& cases = Cases();
  size_t i = 0;
  int steps = 0, plans = 0;
  for (auto _ : state) {
    const planner::Plan p = PlanCase(cases[i++ % cases.size()], method);
    steps += static_cast<int>(p.steps.size());
    ++plans;
  }
  state.counters["steps_per_plan"] = static_cast<double>(steps) / std::max(1, plans);
  state.SetLabel(std::string(planner::SearchMethodName(method)) + ", seed " +
                 std::to_string(kSeed) + ", " + std::to_string(cases.size()) + " scenes");
}
BENCHMARK(BM_Plan)
    ->Arg(static_cast<int>(planner::SearchMethod::kGreedy))
    ->Arg(static_cast<int>(planner::SearchMethod::kDfs))
    ->Arg(static_cast<int>(planner::SearchMethod::kBestFirst))
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The distribution over all scenes, one timed plan each.
void PrintDistribution(planner::SearchMethod method) {
  std::vector<double> total, per_step, perception;
  int solved = 0;
  for (const Case& c : Cases()) {
    const auto t0 = std::chrono::steady_clock::now();
    const planner::Plan p = PlanCase(c, method);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    total.push_back(ms);
    per_step.push_back(ms / std::max<size_t>(1, p.steps.size()));
    perception.push_back(p.timing_ms.perception);
    solved += p.status == planner::PlanStatus::kSolved;
  }
  auto pct = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
  };
  std::printf(
      "%-10s scenes %zu (seed %llu), solved %d: plan ms median %.1f p90 %.1f max %.1f | "
      "per step median %.1f p90 %.1f | perception median %.1f\n",
      planner::SearchMethodName(method), total.size(), static_cast<unsigned long long>(kSeed),
      solved, loop::Median(total), pct(total, 0.9), pct(total, 1.0), loop::Median(per_step),
      pct(per_step, 0.9), loop::Median(perception));
}

}  // namespace
}  // namespace simip

int main(int argc, char** argv) {
  simip::ConfigureRuntime();
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--scenes") == 0) {
      simip::g_scenes = std::atoi(argv[i + 1]);
      for (int k = i; k + 2 <= argc; ++k) argv[k] = argv[k + 2];
      argc -= 2;
      break;
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  simip::PrintDistribution(simip::planner::SearchMethod::kGreedy);
  simip::PrintDistribution(simip::planner::SearchMethod::kDfs);
  simip::PrintDistribution(simip::planner::SearchMethod::kBestFirst);
  benchmark::Shutdown();
  return 0;
}
