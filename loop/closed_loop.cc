#include "loop/closed_loop.h"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/rng.h"
#include "loop/bench.h"
#include "loop/metrics.h"
#include "planner/perception.h"
#include "planner/plan_output.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::loop {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

const sim::BodyState* FindId(const std::vector<sim::BodyState>& s, int id) {
  for (const auto& b : s) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

std::vector<std::string> Outside(const std::vector<sim::BodyState>& states) {
  std::vector<std::string> out;
  for (const auto& s : states) {
    if (!s.is_box && !s.inside_box) out.push_back(s.name);
  }
  return out;
}

/// Judges an executed step against the plan: the object ended in the planned target, in the
/// planned pose, nothing else moved more than 15 mm, nothing fell off the table.
void Judge(const std::vector<sim::BodyState>& before, const std::vector<sim::BodyState>& after,
           const planner::PlanStep& step, bool expect_vertical, const sim::AssetCatalogue& cat,
           StepRecord& rec) {
  const sim::BodyState* moved = sim::FindBody(after, step.object);
  rec.failure.clear();
  if (!moved) {
    rec.failure = "missed_target";
    return;
  }
  rec.ended_in = moved->container;
  const std::vector<std::string> carried_list = sim::CarriedWith(before, step.object);
  const std::set<std::string> carried(carried_list.begin(), carried_list.end());
  for (const auto& s : after) {
    if (!s.is_box && !s.on_table) {
      rec.failure = "fell_off";
      return;
    }
  }
  if (!rec.exec.released) {
    rec.failure = "not_released";
    return;
  }
  const sim::AssetDef& a = cat.Get(moved->asset);
  const double up = a.has_vertical ? 1.0 : (moved->X_WO.linear() * Eigen::Vector3d::UnitZ()).z();
  if (up < 0.9 || (a.has_vertical && moved->vertical != expect_vertical)) {
    rec.failure = "tipped";
    return;
  }
  const std::string want = step.target == "table" ? "" : step.target;
  if (moved->container != want) {
    rec.failure = "missed_target";
    return;
  }
  for (const auto& s : after) {
    if (s.is_box || carried.count(s.name)) continue;
    const sim::BodyState* b = sim::FindBody(before, s.name);
    if (b && (b->X_WO.translation() - s.X_WO.translation()).norm() > 0.015) {
      rec.failure = "disturbed";
      return;
    }
  }
}

}  // namespace

std::vector<std::string> MethodNames() {
  return {"simip", "simip-greedy", "simip-nocompletion", "simip-replan", "best-first", "random"};
}

std::optional<Method> MethodFromName(const std::string& name) {
  using planner::SearchMethod;
  if (name == "simip") return Method{name, SearchMethod::kDfs, true, false};
  if (name == "simip-greedy") return Method{name, SearchMethod::kGreedy, true, false};
  if (name == "simip-nocompletion") return Method{name, SearchMethod::kDfs, false, false};
  if (name == "simip-replan") return Method{name, SearchMethod::kDfs, true, true};
  if (name == "best-first") return Method{name, SearchMethod::kBestFirst, true, false};
  if (name == "best-first-replan") return Method{name, SearchMethod::kBestFirst, true, true};
  if (name == "random") return Method{name, SearchMethod::kRandom, true, false};
  return std::nullopt;
}

RunResult RunClosedLoop(const sim::SceneSpec& scene, const sim::AssetCatalogue& catalogue,
                        const planner::PoseDictionary* dictionary, sim::Renderer& renderer,
                        const LoopOptions& opt) {
  const auto t_start = Clock::now();
  RunResult run;
  run.scene = scene.file;
  run.method = opt.method.name;
  run.seed = opt.seed;

  sim::World world(scene, catalogue);
  world.Settle();
  const CameraRig rig = CameraRig::Default(opt.scale);
  auto t0 = Clock::now();
  sim::Capture cap = sim::CaptureState(world.State(), catalogue, renderer, rig, false);
  run.render_ms += Ms(t0, Clock::now());
  run.initial_rgb = cap.views[0].rgb;
  std::vector<sim::BodyState> states = world.State();
  run.outside_before = Outside(states);

  planner::PerceptionOptions popt;
  popt.completion = opt.method.completion;
  popt.dictionary = dictionary;
  const planner::OraclePerception perception(popt);
  planner::PlannerOptions plan_opt;
  plan_opt.method = opt.method.search;
  plan_opt.seed = opt.seed;

  t0 = Clock::now();
  planner::Plan plan =
      planner::PlanView(cap.views[0], &cap.labels, perception, dictionary, plan_opt);
  run.plan_ms += Ms(t0, Clock::now());
  run.plan = plan;
  run.imagined_success = plan.imagined_success();

  // `current` is the plan being executed; step k of it is next. With re-planning, a new plan
  // is made on the real render after every executed step.
  planner::Plan current = plan;
  size_t k = 0;
  for (int executed = 0; executed < opt.max_steps; ++executed) {
    if (opt.method.replan && executed > 0) {
      if (Outside(states).empty()) break;
      plan_opt.seed = Rng::Derive(opt.seed, static_cast<uint64_t>(executed));
      t0 = Clock::now();
      current = planner::PlanView(cap.views[0], &cap.labels, perception, dictionary, plan_opt);
      run.plan_ms += Ms(t0, Clock::now());
      ++run.replans;
      k = 0;
    }
    if (k >= current.steps.size()) break;
    StepRecord rec;
    rec.planned = current.steps[k];
    const planner::PlanStep& ps = rec.planned;
    const auto& imagined = current.scenes.at(k + 1);
    const planner::Layer* imagined_layer = imagined->Find(ps.object_id);
    const bool expect_vertical = imagined_layer ? imagined_layer->vertical : false;

    const sim::ActionCommand cmd{ps.object, static_cast<double>(ps.place_px.x),
                                 static_cast<double>(ps.place_px.y),
                                 static_cast<double>(ps.rotate_deg), ps.flip};
    t0 = Clock::now();
    const int steps_before = world.steps_taken();
    rec.exec = sim::ExecuteAction(world, cmd, rig.top, cap.views[0].depth, opt.executor);
    run.physics_steps += world.steps_taken() - steps_before;
    run.execute_ms += Ms(t0, Clock::now());
    const std::vector<sim::BodyState> after = world.State();

    t0 = Clock::now();
    cap = sim::CaptureState(after, catalogue, renderer, rig, false);
    run.render_ms += Ms(t0, Clock::now());
    const View& actual = cap.views[0];

    Judge(states, after, ps, expect_vertical, catalogue, rec);
    rec.executed_ok = rec.failure.empty();

    // Fidelity: imagined layers against the rendered instance image, by id.
    const cv::Mat imagined_rgb = imagined->ComposeRgb();
    const cv::Mat imagined_inst = imagined->ComposeInstance();
    for (const auto& layer : imagined->layers) {
      const double iou = MaskIou(imagined_inst == layer.id, actual.instance == layer.id);
      rec.iou_per_object[layer.name] = iou;
      if (layer.id == ps.object_id) {
        rec.mask_iou = iou;
        const double px =
            CentroidDistancePx(imagined_inst == layer.id, actual.instance == layer.id);
        rec.centroid_err_mm = px < 0 ? -1 : px * 1000.0 / rig.top.K(0, 0);
      }
    }
    rec.psnr_db = PsnrDb(imagined_rgb, actual.rgb);
    if (opt.keep_images) {
      rec.imagined_rgb = imagined_rgb;
      rec.actual_rgb = actual.rgb;
    }
    states = after;
    run.steps.push_back(std::move(rec));
    ++k;
  }

  run.final_rgb = cap.views[0].rgb;
  run.outside_after = Outside(states);
  bool all_on_table = true;
  for (const auto& s : states) all_on_table &= s.is_box || s.on_table;
  run.executed_success = run.outside_after.empty() && all_on_table;
  // Why it failed: the first step that did not go as planned, if the plan itself was complete
  // (or re-planned as it went); otherwise the planner.
  if (!run.executed_success) {
    run.failure_class = "planning";
    if (run.imagined_success || opt.method.replan) {
      for (const auto& s : run.steps) {
        if (!s.executed_ok) {
          run.failure_class = "physics:" + s.failure;
          break;
        }
      }
    }
  }
  run.total_ms = Ms(t_start, Clock::now());
  if (!opt.timing) {
    run.plan_ms = run.execute_ms = run.render_ms = run.total_ms = 0;
    run.plan.timing_ms = {};
  }
  return run;
}

Json RunToJson(const RunResult& run) {
  Json j;
  j["format"] = "simip-run/1";
  j["scene"] = run.scene;
  j["method"] = run.method;
  j["seed"] = run.seed;
  j["plan"] = planner::PlanToJson(run.plan);
  Json steps = Json::array();
  for (size_t i = 0; i < run.steps.size(); ++i) {
    const StepRecord& s = run.steps[i];
    Json js;
    js["index"] = i + 1;
    js["object"] = s.planned.object;
    js["target"] = s.planned.target;
    js["rotate_deg"] = s.planned.rotate_deg;
    js["flip"] = s.planned.flip;
    js["valid_in_imagination"] = s.planned.valid;
    js["executed_ok"] = s.executed_ok;
    js["failure"] = s.failure;
    js["ended_in"] = s.ended_in;
    js["mask_iou"] = s.mask_iou;
    js["centroid_err_mm"] = s.centroid_err_mm;
    js["psnr_db"] = s.psnr_db;
    js["released"] = s.exec.released;
    js["physics_steps"] = s.exec.steps;
    Json per = Json::object();
    for (const auto& [name, iou] : s.iou_per_object) per[name] = iou;
    js["iou_per_object"] = per;
    steps.push_back(js);
  }
  j["steps"] = steps;
  j["replans"] = run.replans;
  j["imagined_success"] = run.imagined_success;
  j["executed_success"] = run.executed_success;
  j["objects_outside_before"] = run.outside_before;
  j["objects_outside_after"] = run.outside_after;
  j["failure_class"] = run.failure_class;
  j["physics_steps"] = run.physics_steps;
  j["timing_ms"] = {{"plan", run.plan_ms},
                    {"execute", run.execute_ms},
                    {"render", run.render_ms},
                    {"total", run.total_ms}};
  return j;
}

cv::Mat CompareImage(const StepRecord& step) {
  if (step.imagined_rgb.empty() || step.actual_rgb.empty()) return {};
  cv::Mat diff;
  cv::absdiff(step.imagined_rgb, step.actual_rgb, diff);
  diff *= 3;
  cv::Mat row;
  cv::hconcat(std::vector<cv::Mat>{step.imagined_rgb, step.actual_rgb, diff}, row);
  cv::Mat small;
  cv::resize(row, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  const int w = step.imagined_rgb.cols / 2;
  const char* captions[3] = {"imagined", "actual (physics)", "difference x3"};
  // White text with a black outline, readable on any background.
  auto caption = [&](const char* text, cv::Point at, double scale) {
    cv::putText(small, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(small, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  };
  for (int i = 0; i < 3; ++i) caption(captions[i], cv::Point(i * w + 8, 22), 0.6);
  char line[160];
  std::snprintf(line, sizeof line, "%s -> %s: %s  IoU %.3f  centroid %.1f mm  PSNR %.1f dB",
                step.planned.object.c_str(), step.planned.target.c_str(),
                step.executed_ok ? "ok" : step.failure.c_str(), step.mask_iou, step.centroid_err_mm,
                step.psnr_db);
  caption(line, cv::Point(8, small.rows - 10), 0.5);
  return small;
}

void WriteRunOutputs(const std::string& dir, const RunResult& run) {
  planner::WritePlanOutputs(dir, run.plan, run.initial_rgb);
  for (size_t i = 0; i < run.steps.size(); ++i) {
    const cv::Mat img = CompareImage(run.steps[i]);
    if (img.empty()) continue;
    char name[64];
    std::snprintf(name, sizeof name, "/compare_step_%d.png", static_cast<int>(i + 1));
    WritePngAtomic(dir + name, img);
  }
  if (!run.final_rgb.empty()) WritePngAtomic(dir + "/final.png", run.final_rgb);
  const Json j = RunToJson(run);
  WriteJsonAtomic(dir + "/run.json", j);
  WriteFileAtomic(dir + "/report.html", RunReportHtml(j, dir));
}

}  // namespace simip::loop
