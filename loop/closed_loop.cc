#include "loop/closed_loop.h"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/errors.h"
#include "core/rng.h"
#include "loop/bench.h"
#include "loop/metrics.h"
#include "loop/planner_view.h"
#include "loop/posedict_builder.h"
#include "planner/perception.h"
#include "planner/perception_factory.h"
#include "planner/plan_output.h"
#include "sim/physics/world.h"
#include "sim/physics/world_gripper.h"
#include "sim/render/capture.h"

namespace simip::loop {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

std::vector<ObjectRecord> Records(const std::vector<sim::BodyState>& states,
                                  const sim::SceneVerdict& verdict) {
  std::vector<ObjectRecord> out;
  for (const auto& v : verdict.objects) {
    out.push_back({states.at(static_cast<size_t>(v.body)), v});
  }
  return out;
}

/// Judges an executed step: the gripper took something, nothing fell off, the grasped object
/// was released, rests upright in the planned pose, and lies in what was under the plan's
/// place point (by physics, not by the planner's names); nothing else moved more than 15 mm.
void JudgeStep(const std::vector<sim::BodyState>& before, const std::vector<sim::BodyState>& after,
               const sim::SceneVerdict& verdict, StepRecord& rec) {
  rec.failure.clear();
  if (!rec.exec.grasped) {
    rec.failure = "grasp_missed";
    return;
  }
  const sim::ObjectVerdict* moved = verdict.Find(rec.body);
  rec.grasped = after.at(static_cast<size_t>(rec.body)).name;
  if (rec.grasp_match_iou >= 0 && rec.grasp_match_iou < 0.5) {
    rec.failure = "wrong_object";  // the gripper took something else than the plan's object
    return;
  }
  if (moved) {
    rec.ended_kind = moved->kind;
    rec.ended_in = moved->where;
  }
  if (!verdict.nothing_off_table) {
    rec.failure = "fell_off";
  } else if (rec.exec.lost_grip) {
    rec.failure = "dropped";  // the grip gave way during the carry
  } else if (!rec.exec.released) {
    rec.failure = "not_released";
  } else if (!moved || !moved->at_rest) {
    rec.failure = "moving";
  } else if (moved->tilt_deg > sim::JudgeOptions{}.max_tilt_deg) {
    rec.failure = "tipped";
  } else if (moved->vertical != rec.vertical) {
    rec.failure = "pose";
  } else if (rec.target.where.empty() || moved->kind != rec.target.kind ||
             moved->where != rec.target.where) {
    rec.failure = "missed_target";
  }
  if (!rec.failure.empty()) return;
  std::set<int> carried(rec.carried.begin(), rec.carried.end());
  carried.insert(rec.body);
  for (size_t i = 0; i < after.size(); ++i) {
    if (after[i].is_box || carried.count(static_cast<int>(i))) continue;
    if ((before[i].X_WO.translation() - after[i].X_WO.translation()).norm() > 0.015) {
      rec.failure = "disturbed";
      return;
    }
  }
}

/// Imagination against physics over the moved objects (the planned object and what it carries
/// in imagination) with a mask in imagination or in the render: imagined vs rendered, by id.
/// The planned object is compared with the body the gripper took; what it carries by id when the
/// perception's ids are the renderer's (`same_ids`).
void MeasureFidelity(const planner::ParsedScene& imagined, const planner::PlanStep& ps,
                     const View& actual, const std::vector<sim::BodyState>& after, StepRecord& rec,
                     bool same_ids, const Camera& top, const LoopOptions& opt) {
  const cv::Mat imagined_rgb = imagined.ComposeRgb();
  const cv::Mat imagined_inst = imagined.ComposeInstance();
  cv::Rect moved_box;
  const int grasped_id =
      rec.exec.grasped ? after.at(static_cast<size_t>(rec.body)).id : ps.object_id;
  std::vector<int> moved = {ps.object_id};
  if (same_ids) moved = imagined.Subtree(ps.object_id);
  for (const int id : moved) {
    const int actual_id = id == ps.object_id && !same_ids ? grasped_id : id;
    const cv::Mat mi = imagined_inst == id, ma = actual.instance == actual_id;
    const bool any_i = cv::countNonZero(mi) > 0, any_a = cv::countNonZero(ma) > 0;
    if (!any_i && !any_a) continue;
    if (any_i) moved_box |= cv::boundingRect(mi);
    if (any_a) moved_box |= cv::boundingRect(ma);
    const double iou = MaskIou(mi, ma);
    const planner::Layer* layer = imagined.Find(id);
    rec.iou_per_object[layer ? layer->name : std::to_string(id)] = iou;
    if (id == ps.object_id) {
      rec.fidelity = true;
      rec.mask_iou = iou;
      const double px = CentroidDistancePx(mi, ma);
      rec.centroid_err_mm = px < 0 ? -1 : px * 1000.0 / top.K(0, 0);
    }
  }
  rec.psnr_db = PsnrDb(imagined_rgb, actual.rgb);
  rec.psnr_moved_db =
      moved_box.area() > 0 ? PsnrDb(imagined_rgb(moved_box), actual.rgb(moved_box)) : 0.0;
  if (opt.keep_images) {
    rec.imagined_rgb = imagined_rgb;
    rec.actual_rgb = actual.rgb;
  }
}

}  // namespace

std::vector<std::string> MethodNames() {
  return {"simip",      "simip-greedy", "simip-nocompletion", "simip-norestart", "simip-replan",
          "best-first", "random"};
}

std::optional<Method> MethodFromName(const std::string& name) {
  using planner::SearchMethod;
  if (name == "simip") return Method{name, SearchMethod::kDfs, true, false};
  if (name == "simip-greedy") return Method{name, SearchMethod::kGreedy, true, false};
  if (name == "simip-nocompletion") return Method{name, SearchMethod::kDfs, false, false};
  if (name == "simip-norestart") return Method{name, SearchMethod::kDfs, true, false, false};
  if (name == "simip-replan") return Method{name, SearchMethod::kDfs, true, true};
  if (name == "best-first") return Method{name, SearchMethod::kBestFirst, true, false};
  if (name == "best-first-replan") return Method{name, SearchMethod::kBestFirst, true, true};
  if (name == "random") return Method{name, SearchMethod::kRandom, true, false};
  return std::nullopt;
}

planner::Identity IdentityFromLabels(const SceneLabels& labels) {
  planner::Identity id;
  for (const ObjectLabel& o : labels.objects) {
    if (o.cls == ObjectClass::kBox) {
      id.box = o.name;
    } else {
      id.objects[o.id] = o.name;
      if (!o.asset.empty() && o.asset != o.name) id.assets[o.id] = o.asset;
    }
  }
  for (const CompartmentLabel& c : labels.compartments) id.compartments[c.part] = c.name;
  return id;
}

namespace {

/// A run's renders in its look: the appearance and the dataset look drawn from the options
/// (the flat look when none is asked for), the camera's optics and JPEG on the colour image.
class RunCamera {
 public:
  RunCamera(const LoopOptions& opt, const std::vector<sim::BodyState>& states)
      : appearance_(opt.look.AppearanceOf(Rng::Derive(opt.look_seed, 0xA99E))),
        look_(opt.look.LookOf(states, opt.look_shadows, opt.look_seed,
                              opt.look_textures ? *opt.look_textures : sim::TextureSet())) {}
  sim::Capture Shoot(const std::vector<sim::BodyState>& states,
                     const sim::AssetCatalogue& catalogue, sim::Renderer& renderer,
                     const CameraRig& rig) const {
    sim::Capture c =
        sim::CaptureState(states, catalogue, renderer, rig, false, appearance_, {}, look_);
    if (look_.on) {
      sim::ApplyOptics(look_, c.views[0].rgb);
      sim::ApplyJpeg(look_, c.views[0].rgb);
    }
    return c;
  }

 private:
  sim::Appearance appearance_;
  sim::Look look_;
};

}  // namespace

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
  const RunCamera camera(opt, world.State());
  sim::Capture cap = camera.Shoot(world.State(), catalogue, renderer, rig);
  run.render_ms += Ms(t0, Clock::now());
  run.initial_rgb = cap.views[0].rgb;
  std::vector<sim::BodyState> states = world.State();
  run.box = states.front();
  // Lying/standing as planned: every object keeps its pose unless a step flips it.
  std::map<int, bool> expected_vertical;
  {
    const sim::SceneVerdict v0 = sim::JudgeScene(states, catalogue);
    run.initial_state = Records(states, v0);
    for (const auto& o : v0.objects) {
      expected_vertical[o.body] = o.vertical;
      if (!o.packed) run.outside_before.push_back(o.name);
    }
  }

  // The user's objects are known to the planner as the bundled ones are: by their entries,
  // rendered alone (built on first use and cached).
  std::vector<std::string> assets;
  for (const sim::ObjectSpec& o : scene.objects) assets.push_back(o.asset);
  if (dictionary) {
    bool missing = false;
    for (const std::string& a : assets) {
      const sim::AssetDef* def = catalogue.Find(a);
      missing = missing || (def && def->user && !dictionary->Find(a, false));
    }
    if (missing) {
      run.dictionary = std::make_shared<const planner::PoseDictionary>(
          WithUserAssetEntries(*dictionary, catalogue, assets, renderer));
      dictionary = run.dictionary.get();
    }
  }

  planner::PerceptionOptions popt;
  popt.completion = opt.method.completion;
  popt.dictionary = dictionary;
  popt.box_layout = opt.box_layout;
  popt.unknown_objects = opt.unknown_objects;
  const std::unique_ptr<planner::Perception> perception_ptr =
      opt.external
          ? nullptr
          : planner::MakePerception(opt.perception, popt, opt.models_dir,
                                    opt.method.completion ? opt.completion : "off", opt.view);
  const bool same_ids = perception_ptr && perception_ptr->name() == "oracle";  // layer = body id
  run.perception = perception_ptr ? perception_ptr->name() : "external";
  if (opt.external) run.method = opt.external->name;
  const PlannerView planner_view(opt.view, opt.external ? "external" : opt.perception,
                                 opt.models_dir, opt.scale);
  run.view = opt.view;
  run.box_layout = opt.box_layout && perception_ptr && perception_ptr->name() != "oracle";
  planner::PlannerOptions plan_opt;
  plan_opt.method = opt.method.search;
  plan_opt.seed = opt.seed;
  if (!opt.method.restarts) plan_opt.restart_unit = 0;
  // The planner's side of the wall: images, the camera model and the declared channels.
  auto make_plan = [&](const sim::Capture& c, uint64_t seed) {
    const View seen = planner_view.Make(c.views[0], world.State(), catalogue, renderer);
    if (!planner_view.is_top() && run.planner_view_rgb.empty()) run.planner_view_rgb = seen.rgb;
    const ObserveFn observe = [&c, &seen](unsigned channels) {
      return planner::Observe(seen, channels, IdentityFromLabels(c.labels));
    };
    if (opt.external) return opt.external->plan(observe, seed);
    return planner::PlanView(observe(perception_ptr->channels()), *perception_ptr, dictionary,
                             plan_opt);
  };

  t0 = Clock::now();
  planner::Plan plan;
  try {
    plan = make_plan(cap, opt.seed);
  } catch (const ExternalPlannerError& e) {
    run.planner_error = e.what();
    plan = planner::Plan();
    plan.method = run.method;
    plan.perception = run.perception;
  }
  run.plan_ms += Ms(t0, Clock::now());
  run.plan = plan;
  if (perception_ptr && !same_ids && !plan.scenes.empty()) {
    run.perception_audit = AuditPerception(*plan.scenes.front(), cap.views[0], cap.labels);
  }
  // An external plan imagines nothing: its claim is its status.
  run.imagined_success = opt.external ? run.planner_error.empty() &&
                                            (plan.status == planner::PlanStatus::kSolved ||
                                             plan.status == planner::PlanStatus::kAlreadyPacked)
                                      : plan.imagined_success();

  // `current` is the plan being executed; step k of it is next. With re-planning, a new plan
  // is made on the real render after every executed step, and the planner alone decides from
  // that render whether it is done.
  planner::Plan current = plan;
  size_t k = 0;
  for (int executed = 0; executed < opt.max_steps; ++executed) {
    if (opt.method.replan && executed > 0) {
      plan_opt.seed = Rng::Derive(opt.seed, static_cast<uint64_t>(executed));
      t0 = Clock::now();
      current = make_plan(cap, plan_opt.seed);
      run.plan_ms += Ms(t0, Clock::now());
      ++run.replans;
      k = 0;
    } else if (executed > 0 && opt.external && opt.external->next && run.planner_error.empty()) {
      // A closed-loop planner sees the render after every executed step and says how to go on.
      t0 = Clock::now();
      try {
        const View seen = planner_view.Make(cap.views[0], world.State(), catalogue, renderer);
        const ObserveFn observe = [&cap, &seen](unsigned channels) {
          return planner::Observe(seen, channels, IdentityFromLabels(cap.labels));
        };
        if (std::optional<planner::Plan> next = opt.external->next(observe, executed)) {
          current = std::move(*next);
          k = 0;
          ++run.replans;
        }
      } catch (const ExternalPlannerError& e) {
        run.planner_error = e.what();
        run.plan_ms += Ms(t0, Clock::now());
        break;
      }
      run.plan_ms += Ms(t0, Clock::now());
    }
    if (k >= current.steps.size()) break;
    StepRecord rec;
    rec.planned = current.steps[k];
    const planner::PlanStep& ps = rec.planned;
    // External plans carry no imagined scenes: no fidelity, the grasp checked by name.
    const std::shared_ptr<const planner::ParsedScene> imagined =
        k + 1 < current.scenes.size() ? current.scenes[k + 1] : nullptr;

    const sim::GripperCommand cmd = GripperCommandOf(ps);
    sim::ExecutorOptions eo = opt.executor;
    eo.noise.pos_mm = opt.noise_pos_mm;
    eo.noise.yaw_deg = opt.noise_yaw_deg;
    eo.noise.seed = Rng::Derive(opt.seed ^ 0x6e6f697365ull, static_cast<uint64_t>(executed));
    // What lies under the plan's place point (where it expects the footprint centre), looked at
    // through the object about to be moved and what it carries: the judge's reference for
    // "ended where the plan said".
    {
      const sim::RayHit g = world.RayDown(cmd.grasp_W.x(), cmd.grasp_W.y());
      std::vector<int> ignore;
      if (g.body >= 0) {
        ignore = sim::CarriedBodies(states, g.body);
        ignore.push_back(g.body);
      }
      rec.target = sim::PlaceUnderPoint(world, ps.place_world.x(), ps.place_world.y(), ignore);
    }
    t0 = Clock::now();
    const int steps_before = world.steps_taken();
    sim::WorldGripper gripper(world);
    rec.exec = sim::ExecuteAction(gripper, cmd, eo);
    if (rec.exec.grasped) {
      rec.body = gripper.held_body();
      rec.carried = gripper.carried();
      rec.vertical = states.at(static_cast<size_t>(rec.body)).vertical != ps.flip;
      // Did the gripper take the object the plan meant? The grasped body's visible pixels in
      // the render before the step against the planned object's visible pixels in the scene the
      // step was imagined on (same camera; no names or ids cross: works for any perception).
      const int id = states.at(static_cast<size_t>(rec.body)).id;
      if (imagined) {
        const cv::Mat planned = current.scenes.at(k)->ComposeInstance() == ps.object_id;
        rec.grasp_match_iou = MaskIou(cap.views[0].instance == id, planned);
      } else {
        rec.grasp_match_iou =
            ps.object.empty() ? -1.0 : states.at(static_cast<size_t>(rec.body)).name == ps.object;
      }
    }
    run.physics_steps += world.steps_taken() - steps_before;
    run.execute_ms += Ms(t0, Clock::now());
    const std::vector<sim::BodyState> after = world.State();
    if (rec.exec.grasped) expected_vertical[rec.body] = rec.vertical;
    const sim::SceneVerdict verdict = sim::JudgeScene(after, catalogue, expected_vertical);
    rec.after = Records(after, verdict);

    t0 = Clock::now();
    cap = camera.Shoot(after, catalogue, renderer, rig);
    run.render_ms += Ms(t0, Clock::now());
    const View& actual = cap.views[0];

    JudgeStep(states, after, verdict, rec);
    rec.executed_ok = rec.failure.empty();

    if (imagined)
      MeasureFidelity(*imagined, ps, actual, after, rec, same_ids, rig.top, opt);
    else if (opt.keep_images)
      rec.actual_rgb = actual.rgb;
    states = after;
    run.steps.push_back(std::move(rec));
    ++k;
  }

  run.final_rgb = cap.views[0].rgb;
  run.top_camera = cap.views[0].camera;
  const sim::SceneVerdict final_verdict = sim::JudgeScene(states, catalogue, expected_vertical);
  run.final_state = Records(states, final_verdict);
  for (const auto& o : final_verdict.objects) {
    if (!o.packed) run.outside_after.push_back(o.name);
  }
  run.objects_packed = final_verdict.packed;
  run.objects_total = static_cast<int>(final_verdict.objects.size());
  run.in_box_executed = final_verdict.in_box_lenient;
  bool steps_ok = true;
  for (const auto& s : run.steps) steps_ok &= s.executed_ok;
  run.executed_success = final_verdict.all_packed && steps_ok;
  // Why it failed: the first step that did not go as planned; else, with an incomplete plan,
  // the planner; else the object the strict judge did not accept.
  if (!run.executed_success) {
    if (!run.planner_error.empty()) run.failure_class = "planner_error";
    // A failed plan made on a parse that differs from the truth (a missed or ghost object, a
    // wrong class or pose, a mask IoU below 0.8) is perception's failure.
    if (run.perception_audit && run.perception_audit->differs() && run.failure_class.empty())
      run.failure_class = "perception";
    if (!run.imagined_success && !opt.method.replan && run.failure_class.empty())
      run.failure_class = "planning";
    for (const auto& s : run.steps) {
      if (!run.failure_class.empty()) break;
      if (!s.executed_ok) run.failure_class = "physics:" + s.failure;
    }
    if (run.failure_class.empty()) {
      for (const auto& o : final_verdict.objects) {
        if (!o.packed) {
          run.failure_class = (run.steps.empty() ? "planning:" : "judge:") + o.why;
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

namespace {

Json Vec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json RecordToJson(const ObjectRecord& r) {
  const sim::BodyState& b = r.state;
  const sim::ObjectVerdict& v = r.verdict;
  return {{"name", b.name},
          {"asset", b.asset},
          {"id", b.id},
          {"X_WO", MatToJson(b.X_WO.matrix())},
          {"lin_speed", b.lin_speed},
          {"ang_speed", b.ang_speed},
          {"kind", v.kind},
          {"container", v.where},
          {"tilt_deg", v.tilt_deg},
          {"lying", v.vertical ? "vertical" : "horizontal"},
          {"expected_lying", v.expected_vertical ? "vertical" : "horizontal"},
          {"at_rest", v.at_rest},
          {"in_box_lenient", v.in_box_lenient},
          {"packed", v.packed},
          {"why", v.why}};
}

sim::BodyState StateFromJson(const Json& j) {
  sim::BodyState b;
  b.name = j.at("name").get<std::string>();
  b.asset = j.at("asset").get<std::string>();
  b.id = j.at("id").get<int>();
  b.X_WO.matrix() = MatFromJson(j.at("X_WO"), 4, 4);
  b.lin_speed = j.at("lin_speed").get<double>();
  b.ang_speed = j.at("ang_speed").get<double>();
  return b;
}

}  // namespace

sim::GripperCommand GripperCommandOf(const planner::PlanStep& step) {
  sim::GripperCommand cmd;
  cmd.grasp_W = step.grasp_world;
  cmd.place_gripper_W = step.place_gripper_world;
  cmd.rotate_deg = step.rotate_deg;
  cmd.flip = step.flip;
  cmd.flip_axis_W = step.flip_axis;
  cmd.release_height_m = step.release_height_m;
  return cmd;
}

Json RunToJson(const RunResult& run) {
  Json j;
  j["format"] = "simip-run/2";
  j["scene"] = run.scene;
  j["method"] = run.method;
  j["perception"] = run.perception;
  j["view"] = run.view;
  if (!run.box_layout && run.perception.rfind("learned", 0) == 0) j["box_layout"] = false;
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
    if (s.planned.flip) js["flip_axis"] = Vec3(s.planned.flip_axis);
    js["grasp_world"] = Vec3(s.planned.grasp_world);
    js["place_gripper_world"] = Vec3(s.planned.place_gripper_world);
    js["place_world"] = Vec3(s.planned.place_world);
    js["valid_in_imagination"] = s.planned.valid;
    js["conflict_px"] = s.planned.conflict_px;
    js["executed_ok"] = s.executed_ok;
    js["failure"] = s.failure;
    js["grasped"] = s.grasped;
    js["grasp_match_iou"] = s.grasp_match_iou;
    js["target_under_place_point"] = {{"kind", s.target.kind}, {"where", s.target.where}};
    js["ended_kind"] = s.ended_kind;
    js["ended_in"] = s.ended_in;
    js["fidelity"] = s.fidelity;
    js["mask_iou"] = s.mask_iou;
    js["centroid_err_mm"] = s.centroid_err_mm;
    js["psnr_db"] = s.psnr_db;
    js["psnr_moved_db"] = s.psnr_moved_db;
    js["released"] = s.exec.released;
    js["touched_down"] = s.exec.touched_down;
    js["lost_grip"] = s.exec.lost_grip;
    if (s.exec.grasped) {
      js["contact_world"] = Vec3(s.exec.contact_W);
      js["gripper_target_world"] = Vec3(s.exec.target_W);
    }
    js["physics_steps"] = s.exec.steps;
    Json per = Json::object();
    for (const auto& [name, iou] : s.iou_per_object) per[name] = iou;
    js["iou_per_object"] = per;
    Json st = Json::array();
    for (const auto& r : s.after) st.push_back(RecordToJson(r));
    js["state_after"] = st;
    steps.push_back(js);
  }
  j["steps"] = steps;
  j["replans"] = run.replans;
  j["imagined_success"] = run.imagined_success;
  j["executed_success"] = run.executed_success;
  j["in_box_executed"] = run.in_box_executed;
  j["objects_packed"] =
      run.objects_total ? static_cast<double>(run.objects_packed) / run.objects_total : 1.0;
  j["objects_packed_count"] = run.objects_packed;
  j["objects_total"] = run.objects_total;
  j["objects_outside_before"] = run.outside_before;
  j["objects_outside_after"] = run.outside_after;
  j["failure_class"] = run.failure_class;
  if (!run.planner_error.empty()) j["planner_error"] = run.planner_error;
  if (run.perception_audit) j["perception_audit"] = AuditToJson(*run.perception_audit);
  j["box"] = {
      {"name", run.box.name}, {"asset", run.box.asset}, {"X_WO", MatToJson(run.box.X_WO.matrix())}};
  Json is = Json::array(), fs = Json::array();
  for (const auto& r : run.initial_state) is.push_back(RecordToJson(r));
  for (const auto& r : run.final_state) fs.push_back(RecordToJson(r));
  j["initial_state"] = is;
  j["final_state"] = fs;
  j["physics_steps"] = run.physics_steps;
  j["timing_ms"] = {{"plan", run.plan_ms},
                    {"execute", run.execute_ms},
                    {"render", run.render_ms},
                    {"total", run.total_ms}};
  return j;
}

Rejudged RejudgeRun(const Json& run, const sim::AssetCatalogue& catalogue,
                    const std::string& file) {
  Rejudged out;
  std::vector<sim::BodyState> states;
  std::map<int, bool> expected;
  try {
    if (run.at("format").get<std::string>() != "simip-run/2") {
      throw InputError(file, 0, "format", "not a simip-run/2 file (re-run it with this version)");
    }
    // The box is not recorded as an object; put it first from the scene's box pose.
    const Json& fs = run.at("final_state");
    const Json& box = run.at("box");
    sim::BodyState b;
    b.name = box.at("name").get<std::string>();
    b.asset = box.at("asset").get<std::string>();
    b.id = 1;
    b.X_WO.matrix() = MatFromJson(box.at("X_WO"), 4, 4);
    states.push_back(b);
    for (const Json& o : fs) {
      states.push_back(StateFromJson(o));
      expected[static_cast<int>(states.size()) - 1] =
          o.at("expected_lying").get<std::string>() == "vertical";
    }
    for (const Json& s : run.at("steps")) out.steps_ok &= s.at("executed_ok").get<bool>();
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "final_state", std::string("malformed run file: ") + e.what());
  }
  for (const auto& s : states) {
    if (!catalogue.Find(s.asset)) throw InputError(file, 0, "asset", "unknown asset " + s.asset);
  }
  states = sim::StatesFromRecord(states, catalogue);
  out.verdict = sim::JudgeScene(states, catalogue, expected);
  out.executed_success = out.verdict.all_packed && out.steps_ok;
  if (out.executed_success != run.at("executed_success").get<bool>()) {
    out.disagreements.push_back(std::string("executed_success: recorded ") +
                                (run["executed_success"].get<bool>() ? "true" : "false") +
                                ", re-judged " + (out.executed_success ? "true" : "false"));
  }
  const Json& fs = run.at("final_state");
  for (size_t i = 0; i < out.verdict.objects.size() && i < fs.size(); ++i) {
    const auto& v = out.verdict.objects[i];
    if (fs[i].at("packed").get<bool>() != v.packed) {
      out.disagreements.push_back(v.name + ": recorded packed " +
                                  (fs[i]["packed"].get<bool>() ? "true" : "false") +
                                  ", re-judged " + (v.packed ? "true" : "false"));
    }
  }
  return out;
}

cv::Mat WithStepMarkers(const cv::Mat& image, const Camera& camera, const planner::PlanStep& step) {
  cv::Mat out = image.clone();
  if (out.empty() || camera.width != out.cols || camera.height != out.rows) return out;
  const auto px = [&](const Eigen::Vector3d& p) -> std::optional<cv::Point> {
    if (p.isZero()) return std::nullopt;  // not stated by the plan
    const auto q = camera.Project(p);
    if (!q) return std::nullopt;
    return cv::Point(static_cast<int>(std::lround(q->x())), static_cast<int>(std::lround(q->y())));
  };
  const auto grasp = px(step.grasp_world), place = px(step.place_gripper_world);
  const int r = std::max(6, out.cols / 90), t = std::max(2, out.cols / 400);
  if (grasp && place) cv::line(out, *grasp, *place, cv::Scalar(255, 255, 255), t, cv::LINE_AA);
  if (grasp) {
    cv::circle(out, *grasp, r + t, cv::Scalar(0, 0, 0), t + 2, cv::LINE_AA);
    cv::circle(out, *grasp, r, cv::Scalar(0, 220, 0), t, cv::LINE_AA);
  }
  if (place) {
    cv::drawMarker(out, *place, cv::Scalar(0, 0, 0), cv::MARKER_CROSS, 2 * r + 4, t + 2);
    cv::drawMarker(out, *place, cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 2 * r, t);
  }
  return out;
}

cv::Mat CompareImage(const StepRecord& step, const Camera& camera) {
  if (step.imagined_rgb.empty() || step.actual_rgb.empty()) return {};
  cv::Mat diff;
  cv::absdiff(step.imagined_rgb, step.actual_rgb, diff);
  diff *= 3;
  cv::Mat row;
  cv::hconcat(std::vector<cv::Mat>{WithStepMarkers(step.imagined_rgb, camera, step.planned),
                                   WithStepMarkers(step.actual_rgb, camera, step.planned), diff},
              row);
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
  RemoveOwnedFiles(dir, "compare_step_", ".png");
  RemoveOwnedFiles(dir, "actual_step_", ".png");
  for (size_t i = 0; i < run.steps.size(); ++i) {
    const StepRecord& s = run.steps[i];
    char name[64];
    if (const cv::Mat img = CompareImage(s, run.top_camera); !img.empty()) {
      std::snprintf(name, sizeof name, "/compare_step_%02d.png", static_cast<int>(i + 1));
      WritePngAtomic(dir + name, img);
    } else if (!s.actual_rgb.empty()) {
      // Nothing imagined (a plan from elsewhere): the render after the step, with its markers.
      std::snprintf(name, sizeof name, "/actual_step_%02d.png", static_cast<int>(i + 1));
      WritePngAtomic(dir + name, WithStepMarkers(s.actual_rgb, run.top_camera, s.planned));
    }
  }
  if (!run.final_rgb.empty()) WritePngAtomic(dir + "/final.png", run.final_rgb);
  if (!run.planner_view_rgb.empty())
    WritePngAtomic(dir + "/planner_view.png", run.planner_view_rgb);
  const Json j = RunToJson(run);
  WriteJsonAtomic(dir + "/run.json", j);
  WriteFileAtomic(dir + "/report.html", RunReportHtml(j, dir));
}

}  // namespace simip::loop
