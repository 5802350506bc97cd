#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <tuple>

#include "app/commands.h"
#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/io.h"
#include "core/labels.h"
#include "loop/bench.h"
#include "loop/closed_loop.h"
#include "loop/expect.h"
#include "loop/external_planner.h"
#include "loop/planner_view.h"
#include "loop/posedict_builder.h"
#include "planner/perception.h"
#include "planner/perception_factory.h"
#include "planner/plan_input.h"
#include "planner/plan_output.h"
#include "planner/search.h"
#include "sim/dataset/generator.h"
#include "sim/physics/world.h"
#include "sim/render/capture.h"

namespace simip::app {
namespace fs = std::filesystem;
namespace {

/// The look of a closed loop's renders; the side cameras (--view ipm…) keep the flat look, so
/// the two are not combined.
sim::Randomize LoopLook(const LookArgs& look, const std::string& view) {
  sim::Randomize r = ParseRenderRandomize(look.randomize, look.textures, false);
  if ((!r.Names().empty() || look.shadows == "on") && view != "top") {
    throw InputError("--view", 0, "", "a look (--randomize, --shadows) is for --view top");
  }
  return r;
}

planner::PoseDictionary LoadDictionary(const std::string& dir_arg) {
  const std::string dir = dir_arg.empty() ? DefaultPosedictDir() : dir_arg;
  if (!std::filesystem::exists(dir + "/posedict.json")) {
    throw InputError(dir + "/posedict.json", 0, "",
                     "pose dictionary missing; build it with `simip posedict --out " + dir + "`");
  }
  return planner::PoseDictionary::Load(dir);
}

void CheckPerception(const std::string& p) {
  if (p != "oracle" && p != "learned" && p != "learned-rgbd" && p != "learned-flat") {
    throw InputError(
        "--perception", 0, "",
        "unknown perception '" + p + "' (oracle, learned, learned-rgbd, learned-flat)");
  }
}

}  // namespace

std::string DefaultModelsDir() {
  if (const char* env = std::getenv("SIMIP_MODELS"); env && *env) return env;
  return std::string(SIMIP_SOURCE_DIR) + "/models/learned";
}

std::string DefaultPosedictDir() {
  if (const char* env = std::getenv("SIMIP_POSEDICT"); env && *env) return env;
  return std::string(SIMIP_SOURCE_DIR) + "/models/posedict";
}

int RunPlan(const PlanArgs& args) {
  const auto method = planner::SearchMethodFromName(args.search);
  if (!method)
    throw InputError("--search", 0, "",
                     "unknown search '" + args.search + "' (greedy, dfs, best-first, random)");
  planner::CheckCompletion(args.completion);
  planner::PoseDictionary dict = LoadDictionary(args.posedict);
  planner::PerceptionOptions popt;
  popt.dictionary = &dict;
  popt.box_layout = args.box_layout == "on";
  popt.unknown_objects = args.unknown_objects == "on";
  const auto perception = planner::MakePerception(
      args.perception, popt, args.models.empty() ? DefaultModelsDir() : args.models,
      args.completion, args.view);

  // The top view: a picture and its camera alone (--rgb), or a render of the scene.
  View view;
  planner::Identity identity;
  if (!args.rgb.empty()) {
    if (!args.scene.empty() || args.random_scene)
      throw InputError("--rgb", 0, "", "give a scene or --rgb IMAGE.png, not both");
    if (args.view != "top")
      throw InputError("--view", 0, "", "a picture is the top view: --view needs a scene");
    if (args.camera.empty())
      throw InputError("--camera", 0, "", "--rgb needs --camera CAMERA.json");
    if (perception->channels() != 0) {
      throw InputError(
          "--perception", 0, "",
          "'" + args.perception + "' reads label images a picture does not have; use learned");
    }
    if (!std::filesystem::is_regular_file(args.rgb))
      throw InputError(args.rgb, 0, "", "image missing");
    view.rgb = ReadImageFile(args.rgb, cv::IMREAD_COLOR);
    if (view.rgb.empty()) throw InputError(args.rgb, 0, "", "missing or unreadable image");
    Json j;
    try {
      const std::string text = ReadFile(args.camera);
      if (!Json::accept(text)) throw InputError(args.camera, 0, "", "not JSON");
      j = Json::parse(text);
      // A labels.json is accepted too: its top camera.
      if (j.contains("cameras")) j = j.at("cameras").at("top");
      view.camera = CameraFromJson(j);
    } catch (const Json::exception& e) {
      throw InputError(args.camera, 0, "",
                       std::string("not a camera (K, X_WC, width, height): ") + e.what());
    }
    view.camera.name = "top";
    if (view.camera.width != view.rgb.cols || view.camera.height != view.rgb.rows) {
      throw InputError(args.camera, 0, "",
                       "camera is " + std::to_string(view.camera.width) + "x" +
                           std::to_string(view.camera.height) + ", the image " +
                           std::to_string(view.rgb.cols) + "x" + std::to_string(view.rgb.rows));
    }
  } else {
    const auto& catalogue = Catalogue(args.common);
    const sim::SceneSpec scene = SceneFromArgs(args.common, args.scene, args.random_scene);
    sim::World world(scene, catalogue);
    world.Settle();
    sim::Renderer renderer(catalogue);
    std::vector<std::string> assets;
    for (const sim::ObjectSpec& o : scene.objects) assets.push_back(o.asset);
    dict = loop::WithUserAssetEntries(dict, catalogue, assets, renderer);
    const sim::Capture cap =
        sim::CaptureState(world.State(), catalogue, renderer, CameraRig::Default(), false);
    const loop::PlannerView seen(args.view, args.perception,
                                 args.models.empty() ? DefaultModelsDir() : args.models, 1.0);
    view = seen.Make(cap.views[0], world.State(), catalogue, renderer);
    identity = loop::IdentityFromLabels(cap.labels);
  }
  planner::PlannerOptions opt;
  opt.method = *method;
  opt.seed = args.common.seed;
  planner::Plan plan = planner::PlanView(planner::Observe(view, perception->channels(), identity),
                                         *perception, &dict, opt);
  if (args.no_timing) plan.timing_ms = {};
  planner::WritePlanOutputs(args.common.out, plan, view.rgb);
  if (!args.common.quiet) {
    std::printf("%s: %zu steps (%s, %s perception, seed %llu); plan in %s/plan.txt\n",
                planner::PlanStatusName(plan.status), plan.steps.size(), args.search.c_str(),
                perception->name().c_str(), static_cast<unsigned long long>(args.common.seed),
                args.common.out.c_str());
  }
  return 0;
}

int RunRun(const RunArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  CheckPerception(args.perception);
  const std::string name = args.replan && args.method == "simip" ? "simip-replan" : args.method;
  auto method = loop::MethodFromName(name);
  if (!method) throw InputError("--method", 0, "", "unknown method '" + name + "'");
  if (args.replan) method->replan = true;
  planner::CheckCompletion(args.completion);
  const sim::SceneSpec scene = SceneFromArgs(args.common, args.scene, args.random_scene);
  const planner::PoseDictionary dict = LoadDictionary(args.posedict);
  sim::Renderer renderer(catalogue);
  loop::LoopOptions lo;
  lo.method = *method;
  lo.seed = args.common.seed;
  lo.timing = !args.no_timing;
  lo.perception = args.perception;
  lo.completion = args.completion;
  lo.view = args.view;
  lo.box_layout = args.box_layout == "on";
  lo.unknown_objects = args.unknown_objects == "on";
  lo.look = LoopLook(args.look, args.view);
  lo.look_shadows = args.look.shadows == "on";
  lo.look_textures =
      std::make_shared<const sim::TextureSet>(sim::TextureSet::FromArg(args.look.textures));
  lo.look_seed = args.common.seed;
  lo.models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  lo.scale = args.scale;
  std::tie(lo.noise_pos_mm, lo.noise_yaw_deg) = ParseNoise("--exec-noise", args.exec_noise);
  if (!args.plan_file.empty()) {
    lo.external = loop::FixedPlanner(planner::LoadPlanFile(args.plan_file));
  } else if (!args.planner_cmd.empty()) {
    // Kept for a look: the observation files and the planner's stderr.
    lo.external =
        loop::CommandPlanner(args.planner_cmd, args.common.out + "/planner", args.planner_timeout);
  }
  const loop::RunResult run = loop::RunClosedLoop(scene, catalogue, &dict, renderer, lo);
  loop::WriteRunOutputs(args.common.out, run);
  if (args.random_scene || loop::ParseBenchSceneId(args.scene))
    WriteJsonAtomic(args.common.out + "/scene.json", sim::SceneToJson(scene));
  const std::string expect =
      scene.has_expect ? loop::CheckExpect(scene.expect.For(run.method), run).why : "";
  if (!args.common.quiet) {
    if (!run.planner_error.empty()) std::printf("planner error: %s\n", run.planner_error.c_str());
    std::printf("plan: %s, %zu steps (%s); %s %s\n", planner::PlanStatusName(run.plan.status),
                run.plan.steps.size(), run.method.c_str(),
                lo.external ? "the planner says solved:" : "imagined success",
                run.imagined_success ? "yes" : "no");
    int ok = 0;
    for (const auto& s : run.steps) ok += s.executed_ok;
    std::printf("executed: %d/%zu steps as planned; executed success %s%s%s\n", ok,
                run.steps.size(), run.executed_success ? "yes" : "no",
                run.failure_class.empty() ? "" : ", failure ", run.failure_class.c_str());
    // Name only the images this run wrote (a plan from elsewhere has no imagined ones).
    const std::string& out = args.common.out;
    std::vector<std::string> images;
    for (const char* f : {"step_00.png", "final.png"}) {
      if (std::filesystem::exists(out + "/" + f)) images.push_back(out + "/" + f);
    }
    // The per-step images written (compare_step_k: imagined | actual; actual_step_k: a plan
    // from elsewhere, nothing imagined), first … last of each kind.
    for (const char* kind : {"compare_step_", "actual_step_"}) {
      auto file = [&out, kind](size_t k) {
        char rel[48];
        std::snprintf(rel, sizeof rel, "/%s%02d.png", kind, static_cast<int>(k));
        return out + rel;
      };
      size_t last = 0;
      for (size_t k = 1; k <= run.steps.size(); ++k) {
        if (std::filesystem::exists(file(k))) last = k;
      }
      if (last > 0) images.push_back(last == 1 ? file(1) : file(1) + " … " + file(last));
    }
    std::string list;
    for (const auto& i : images) list += (list.empty() ? "" : ", ") + i;
    std::printf("images: %s; report: %s/report.html\n", list.empty() ? "none" : list.c_str(),
                out.c_str());
    if (scene.has_expect && args.check_expect) {
      std::printf("expect: %s\n", expect.empty() ? "met" : expect.c_str());
    }
  }
  if (args.check_expect && !expect.empty()) {
    std::fprintf(stderr, "expectation not met: %s\n", expect.c_str());
    return 1;
  }
  // A planner that crashed, timed out or answered nonsense fails the command, so CI notices
  // (the run's outputs are written all the same).
  if (!run.planner_error.empty()) {
    std::fprintf(stderr, "error: the planner failed: %s\n", run.planner_error.c_str());
    return 1;
  }
  return 0;
}

int RunBenchCommand(const BenchArgs& args) {
  CheckPerception(args.perception);
  loop::BenchOptions o;
  o.out = args.common.out;
  o.scenes = args.scenes;
  o.seed = args.common.seed;
  o.jobs = args.jobs;
  o.scale = args.scale;
  o.timing = !args.no_timing;
  o.quiet = args.common.quiet;
  o.assets_dir = args.common.AssetDirs();
  o.posedict_dir = args.posedict.empty() ? DefaultPosedictDir() : args.posedict;
  LoadDictionary(o.posedict_dir);  // fail early with a clear message
  o.planner_cmd = args.planner_cmd;
  o.planner_name = args.planner_name;
  o.planner_timeout_s = args.planner_timeout;
  if (!o.planner_cmd.empty() && loop::MethodFromName(o.planner_name)) {
    throw InputError("--planner-name", 0, "",
                     "'" + o.planner_name + "' is a built-in method: choose another name");
  }
  std::stringstream ss(!o.planner_cmd.empty() && !args.methods_given ? o.planner_name
                                                                     : args.methods);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!o.planner_cmd.empty() && item == o.planner_name) {
      loop::Method m;
      m.name = item;
      o.methods.push_back(m);
      continue;
    }
    const auto m = loop::MethodFromName(item);
    if (!m) throw InputError("--methods", 0, "", "unknown method '" + item + "'");
    o.methods.push_back(*m);
  }
  if (o.methods.empty()) throw InputError("--methods", 0, "", "no method given");
  ResolveShard(args.shard_index, args.num_shards, &o.shard_index, &o.num_shards);
  o.scene_set = args.scene_set;
  if (!args.common.objects.empty()) {
    if (o.scene_set == "paper") {
      throw InputError("--objects", 0, "",
                       "the paper scene set draws the paper's objects; use --scene-set random");
    }
    o.objects = sim::ParseObjectList(args.common.objects, Catalogue(args.common));
  }
  o.perception = args.perception;
  planner::CheckCompletion(args.completion);
  o.completion = args.completion;
  o.view = args.view;
  o.box_layout = args.box_layout == "on";
  o.unknown_objects = args.unknown_objects == "on";
  o.look = LoopLook(args.look, args.view);
  o.look_shadows = args.look.shadows == "on";
  o.look_textures = args.look.textures;
  o.models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  loop::PlannerView(o.view, o.planner_cmd.empty() ? o.perception : "external", o.models_dir,
                    o.scale);  // fail early, not in every worker
  o.folds = args.folds;
  o.random_repeats = args.random_repeats > 0 ? args.random_repeats : (args.folds > 1 ? 4 : 1);
  std::tie(o.noise_pos_mm, o.noise_yaw_deg) = ParseNoise("--exec-noise", args.exec_noise);
  if (!args.exec_noise_sweep.empty()) {
    // One bench per noise level (yaw σ = position σ / 2 degrees), then one table.
    std::vector<double> levels;
    std::stringstream ls(args.exec_noise_sweep);
    std::string lv;
    while (std::getline(ls, lv, ',')) levels.push_back(ParseNoise("--exec-noise-sweep", lv).first);
    std::vector<std::pair<double, Json>> results;
    for (double mm : levels) {
      loop::BenchOptions oi = o;
      char sub[64];
      std::snprintf(sub, sizeof sub, "/noise_%gmm", mm);
      oi.out = o.out + sub;
      oi.noise_pos_mm = mm;
      oi.noise_yaw_deg = mm / 2;
      loop::RunBench(oi);
      if (o.num_shards == 1)
        results.emplace_back(mm, Json::parse(ReadFile(oi.out + "/results.json")));
    }
    if (o.num_shards == 1) {
      std::ostringstream md;
      md << "# Executed plan success against execution noise\n\n"
         << "Gaussian noise on the gripper: its grasp and place points (σ per axis, mm) and its "
            "wrist turn "
            "(σ = half the position σ, degrees); "
         << o.scenes * std::max(1, o.folds) << " " << o.scene_set << " scenes, seed " << o.seed
         << ". 95% Wilson intervals in brackets.\n\n| method |";
      for (const auto& r : results) md << " " << r.first << " mm |";
      md << "\n|---|";
      for (size_t i = 0; i < results.size(); ++i) md << "---|";
      md << "\n";
      Json sweep = Json::object();
      for (const auto& m : o.methods) {
        md << "| " << m.name << " |";
        for (const auto& [mm, r] : results) {
          const Json& mj = r["methods"][m.name];
          char cell[96];
          std::snprintf(cell, sizeof cell, " %.1f%% [%.1f, %.1f] |",
                        100 * mj["plan_success_executed"].get<double>(),
                        100 * mj["plan_success_executed_ci"][0].get<double>(),
                        100 * mj["plan_success_executed_ci"][1].get<double>());
          md << cell;
          sweep[m.name][std::to_string(mm)] = mj["plan_success_executed"];
        }
        md << "\n";
      }
      WriteFileAtomic(o.out + "/noise_sweep.md", md.str());
      WriteJsonAtomic(o.out + "/noise_sweep.json", sweep);
      if (!args.common.quiet) std::printf("%s", md.str().c_str());
    }
    return 0;
  }
  const int runs = loop::RunBench(o);
  if (!args.common.quiet) {
    if (o.num_shards == 1) {
      std::printf("%d runs; results in %s/results.md and %s/report.html (seed %llu)\n", runs,
                  o.out.c_str(), o.out.c_str(), static_cast<unsigned long long>(o.seed));
    } else {
      std::printf("shard %d/%d: %d runs in %s/runs; join with `simip merge`\n", o.shard_index,
                  o.num_shards, runs, o.out.c_str());
    }
  }
  return 0;
}

int RunJudge(const JudgeArgs& args) {
  const auto& catalogue = Catalogue(args.common);
  const std::string file = args.run_dir + "/run.json";
  Json run;
  try {
    run = Json::parse(ReadFile(file));
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "", std::string("malformed run.json: ") + e.what());
  }
  const loop::Rejudged r = loop::RejudgeRun(run, catalogue, file);
  if (!args.common.quiet) {
    for (const auto& o : r.verdict.objects) {
      std::printf("%-14s %-12s %-24s tilt %5.1f°  %s%s%s\n", o.name.c_str(), o.kind.c_str(),
                  o.where.c_str(), o.tilt_deg, o.packed ? "packed" : "NOT packed",
                  o.why.empty() ? "" : ": ", o.why.c_str());
    }
    std::printf("steps as planned: %s; objects packed: %d/%zu; executed success: %s\n",
                r.steps_ok ? "yes" : "no", r.verdict.packed, r.verdict.objects.size(),
                r.executed_success ? "yes" : "no");
    for (const auto& d : r.disagreements) std::printf("disagrees with run.json: %s\n", d.c_str());
  }
  return r.disagreements.empty() ? 0 : 1;
}

int RunMerge(const MergeArgs& args) {
  if (args.dirs.empty()) throw InputError("DIR", 0, "", "at least one bench directory is required");
  if (sim::IsDatasetDir(args.dirs[0])) {
    // A dataset has no conventional home: where it goes is the user's to say.
    if (args.common.out.empty())
      throw InputError("--out", 0, "", "merging dataset shards needs --out DIR (the dataset)");
    sim::MergeDataset(args.dirs, args.common.out, args.common.quiet);
    if (!args.common.quiet)
      std::printf("merged %zu dirs into %s/annotations.json\n", args.dirs.size(),
                  args.common.out.c_str());
    return 0;
  }
  const std::string out = args.common.out.empty() ? "out/bench" : args.common.out;
  loop::MergeBench(args.dirs, out);
  if (!args.common.quiet)
    std::printf("merged %zu dirs into %s/results.json\n", args.dirs.size(), out.c_str());
  return 0;
}

int RunPosedict(const PosedictArgs& args) {
  std::error_code ec;
  if (!args.force && fs::exists(args.common.out) &&
      fs::equivalent(args.common.out, DefaultPosedictDir(), ec)) {
    throw InputError("--out", 0, "",
                     args.common.out +
                         " is the dictionary the planner loads by default: pass --force to "
                         "overwrite it");
  }
  const auto& catalogue = Catalogue(args.common);
  sim::Renderer renderer(catalogue);
  std::vector<std::string> bundled, user;
  for (const std::string& name : catalogue.ObjectNames())
    (catalogue.Get(name).user ? user : bundled).push_back(name);
  if (!args.common.assets.empty()) {
    // The user's objects: their entries in the cache the planner reads them from (else built
    // there on first use).
    for (const std::string& name : user) {
      bool built = false;
      const planner::PoseDictionary e = loop::UserAssetEntries(catalogue, name, renderer, &built);
      if (!args.common.quiet)
        std::printf("%s: %zu %s %s %s/\n", name.c_str(), e.size(),
                    e.size() == 1 ? "entry" : "entries", built ? "built in" : "already in",
                    loop::PosedictCacheDir().c_str());
    }
    return 0;
  }
  const planner::PoseDictionary dict = loop::BuildPoseDictionary(catalogue, renderer, 1.0, bundled);
  dict.Save(args.common.out);
  if (!args.common.quiet)
    std::printf("%zu entries written to %s/\n", dict.size(), args.common.out.c_str());
  return 0;
}

}  // namespace simip::app
