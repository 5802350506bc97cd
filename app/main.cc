// simip — the command-line entry point. Only this file parses command lines.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "app/commands.h"
#include "core/errors.h"
#include "core/runtime.h"

namespace {

using simip::app::CommonOptions;

// Which of the shared options a command has: only those it acts on are offered.
enum : unsigned { kOut = 1, kSeed = 2, kQuiet = 4, kAssets = 8, kAll = 15 };

void AddCommon(CLI::App* cmd, CommonOptions& o, const std::string& default_out,
               unsigned which = kAll) {
  o.out = default_out;
  if (which & kOut) cmd->add_option("--out", o.out, "output directory")->capture_default_str();
  // A string first: CLI11 would wrap "-1" to 2^64 - 1 and clamp 2^64 silently.
  if (which & kSeed) {
    cmd->add_option_function<std::string>(
           "--seed",
           [&o](const std::string& v) {
             const bool digits = !v.empty() && v.size() <= 20 &&
                                 v.find_first_not_of("0123456789") == std::string::npos;
             errno = 0;
             const unsigned long long x = digits ? std::strtoull(v.c_str(), nullptr, 10) : 0;
             if (!digits || errno == ERANGE) {
               throw CLI::ValidationError("--seed", "'" + v +
                                                        "' is not an integer in 0 … "
                                                        "18446744073709551615");
             }
             o.seed = x;
           },
           "random seed (0 … 2^64 - 1)")
        ->type_name("UINT")
        ->default_str(std::to_string(o.seed));
  }
  if (which & kQuiet) cmd->add_flag("--quiet", o.quiet, "no progress output");
  if (which & kAssets)
    cmd->add_option("--assets", o.assets,
                    "a folder of your assets, beside the bundled ones (repeatable; also "
                    "$SIMIP_ASSETS, colon-separated)")
        ->type_name("DIR");
}

void AddObjectsOption(CLI::App& cmd, CommonOptions& o) {
  cmd.add_option("--objects", o.objects,
                 "random scenes from these assets, with counts (jar*3,mug,red_apple; your own with "
                 "--assets); default: a random subset of the bundled objects")
      ->type_name("LIST");
}

/// The closed loop's flags, with one name, one help and one default wherever they appear.
void AddCompletionOption(CLI::App& cmd, std::string& value, const std::string& more = "") {
  cmd.add_option("--completion", value,
                 "learned | oracle | off | on (learned for learned perception, else oracle)" + more)
      ->capture_default_str();
}

void AddViewOption(CLI::App& cmd, std::string& value) {
  cmd.add_option("--view", value,
                 "top view the planner sees: top | ipm | ipm-corrected (side cameras; learned)")
      ->capture_default_str();
}

void AddExecNoiseOption(CLI::App& cmd, std::string& value) {
  cmd.add_option("--exec-noise", value,
                 "POS_MM,YAW_DEG: seeded Gaussian noise on grasp/place points and yaw (default "
                 "none)");
}

void AddScaleOption(CLI::App& cmd, double& value) {
  cmd.add_option("--scale", value, "resolution scale of the cameras (1 = 1024x768)")
      ->capture_default_str()
      ->check(CLI::Range(0.125, 2.0));
}

void AddModelsOption(CLI::App& cmd, std::string& value) {
  cmd.add_option("--models", value, "learned weights folder (default models/learned)");
}

// What SCENE may be, wherever a command takes one.
constexpr const char* kSceneHelp =
    "a scene file (simip-scene/1, docs/scenes.md) or a bench scene id: paper:SEED:INDEX or "
    "random:SEED:INDEX, as a bench run's \"scene\" names it";

void AddUnknownObjectsOption(CLI::App& cmd, std::string& value) {
  cmd.add_option("--unknown-objects", value,
                 "learned perception: report an object of a class the weights do not know as "
                 "\"unknown\" where the detector's weak evidence is split between classes (on), "
                 "or leave it undetected (off)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
}

void AddBoxLayoutOption(CLI::App& cmd, std::string& value) {
  cmd.add_option("--box-layout", value,
                 "learned perception: compartments from the box's fitted layout (on) or the "
                 "segmenter's place-on regions alone (off)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
}

/// The dataset look's flags, on render and generate; `randomize_help` lists the kinds.
void AddChannelsOption(CLI::App& cmd, std::string& channels) {
  cmd.add_option("--channels", channels,
                 "geometry channels besides the labels, as 16-bit PNGs: normals (camera frame), "
                 "nocs (object coordinates normalised by the object's bounding box)");
}

void AddLookOptions(CLI::App& cmd, std::string& randomize, std::string& shadows,
                    std::string& textures, const char* randomize_help) {
  cmd.add_option("--randomize", randomize, randomize_help);
  cmd.add_option("--shadows", shadows,
                 "the dataset look with the key light's shadows (soft, shadow-mapped) in every "
                 "image; --randomize shadows draws them instead")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd.add_option("--textures", textures,
                 "a folder of images (png, jpg, bmp, tif): every randomised texture comes from "
                 "it; builtin (the default): the procedural wood, fabric, noise, stripes, "
                 "marble; builtin:held-out: their variants no other set draws (a test domain)");
}

constexpr const char* kLookKinds =
    "distractors (1-4 objects that are not the task's), textures (table, box, objects), materials "
    "(specular, roughness), shadows, background, "
    "blur, exposure (and white balance), jpeg";

}  // namespace

int main(int argc, char** argv) {
  simip::RestartWithHugePages(argv);
  simip::ConfigureRuntime();
  CLI::App app{"simip — a physics-backed testbed for image-based task planning"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("simip ") + SIMIP_VERSION);

  simip::app::RenderArgs render;
  auto* c_render = app.add_subcommand("render", "settle a scene and render every camera");
  AddCommon(c_render, render.common, "out/render");
  c_render->add_option("SCENE", render.scene, kSceneHelp);
  c_render->add_flag("--random-scene", render.random_scene, "draw a random scene from --seed");
  AddObjectsOption(*c_render, render.common);
  c_render->add_flag("--top-only", render.top_only, "render the top camera only");
  static const std::string loop_kinds =
      std::string("the look of every render, drawn per scene from --seed: lighting, table, ") +
      kLookKinds + " but distractors (or all); default: the flat look the networks were trained on";
  static const std::string render_kinds =
      std::string("kinds drawn from --seed as generate draws them per capture: lighting, table, ") +
      kLookKinds + " (or all); camera and noise are generate's (it records them per capture)";
  AddLookOptions(*c_render, render.randomize, render.shadows, render.textures,
                 render_kinds.c_str());
  AddChannelsOption(*c_render, render.channels);
  c_render->add_flag("--randomize-appearance", render.randomize_appearance,
                     "the same as --randomize lighting,table");
  AddScaleOption(*c_render, render.scale);

  simip::app::SelfcheckArgs selfcheck;
  auto* c_self = app.add_subcommand("selfcheck", "headless rendering self-test");
  AddCommon(c_self, selfcheck.common, "");

  simip::app::PlanArgs plan;
  auto* c_plan = app.add_subcommand("plan", "perceive, imagine and search: the symbolic plan");
  AddCommon(c_plan, plan.common, "out/plan");
  c_plan->add_option("SCENE", plan.scene, kSceneHelp);
  c_plan->add_flag("--random-scene", plan.random_scene, "draw a random scene from --seed");
  AddObjectsOption(*c_plan, plan.common);
  c_plan->add_option("--search", plan.search, "greedy | dfs | best-first | random")
      ->capture_default_str();
  AddCompletionOption(*c_plan, plan.completion);
  c_plan
      ->add_option("--perception", plan.perception,
                   "oracle | learned | learned-rgbd | learned-flat")
      ->capture_default_str();
  AddViewOption(*c_plan, plan.view);
  AddBoxLayoutOption(*c_plan, plan.box_layout);
  AddUnknownObjectsOption(*c_plan, plan.unknown_objects);
  AddModelsOption(*c_plan, plan.models);
  c_plan->add_option("--rgb", plan.rgb, "plan from this top-view picture alone (no scene)");
  c_plan->add_option("--camera", plan.camera, "camera JSON for --rgb (K, X_WC, width, height)");
  c_plan->add_option("--posedict", plan.posedict, "pose dictionary directory");
  c_plan->add_flag("--no-timing", plan.no_timing, "write 0 for timings (byte-identical output)");

  simip::app::RunArgs run;
  auto* c_run = app.add_subcommand("run", "plan, execute in physics, compare imagined and actual");
  AddCommon(c_run, run.common, "out/run");
  c_run->add_option("SCENE", run.scene, kSceneHelp);
  c_run->add_flag("--random-scene", run.random_scene, "draw a random scene from --seed");
  AddObjectsOption(*c_run, run.common);
  c_run
      ->add_option("--method", run.method,
                   "simip | simip-greedy | simip-nocompletion | simip-norestart | simip-replan | "
                   "best-first | random")
      ->capture_default_str();
  c_run->add_flag("--replan", run.replan, "re-plan after every executed step");
  AddCompletionOption(*c_run, run.completion);
  c_run
      ->add_option("--perception", run.perception, "oracle | learned | learned-rgbd | learned-flat")
      ->capture_default_str();
  AddViewOption(*c_run, run.view);
  AddBoxLayoutOption(*c_run, run.box_layout);
  AddUnknownObjectsOption(*c_run, run.unknown_objects);
  AddLookOptions(*c_run, run.look.randomize, run.look.shadows, run.look.textures,
                 loop_kinds.c_str());
  AddModelsOption(*c_run, run.models);
  AddScaleOption(*c_run, run.scale);
  c_run->add_option("--posedict", run.posedict, "pose dictionary directory");
  c_run->add_flag("--no-timing", run.no_timing, "write 0 for timings (byte-identical output)");
  c_run->add_flag("--check-expect", run.check_expect,
                  "exit 1 if the scene's expect block is not met");
  AddExecNoiseOption(*c_run, run.exec_noise);
  c_run->add_option("--planner-cmd", run.planner_cmd,
                    "plan with this external command (JSON lines, docs/protocol.md)");
  c_run->add_option("--planner-timeout", run.planner_timeout, "seconds for the external planner")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 86400.0));

  simip::app::RunArgs execute;
  auto* c_execute = app.add_subcommand(
      "execute", "execute someone else's plan.json in physics and judge it (as run does)");
  AddCommon(c_execute, execute.common, "out/execute");
  c_execute->add_option("SCENE", execute.scene, kSceneHelp)->required();
  c_execute->add_option("--plan", execute.plan_file, "plan.json (docs/outputs.md)")->required();
  c_execute->add_flag("--no-timing", execute.no_timing, "write 0 for timings");
  AddExecNoiseOption(*c_execute, execute.exec_noise);
  c_execute->add_flag("--check-expect", execute.check_expect,
                      "exit 1 if the scene's expect block is not met");

  simip::app::CheckArgs check;
  auto* c_check = app.add_subcommand(
      "check", "run scenario files (scenes with an expect block) against their expectations");
  AddCommon(c_check, check.common, "");
  check.common.out.clear();
  c_check->add_option("PATH", check.paths, "scenario files or folders (recursive)")->required();
  c_check->add_option("--method", check.method, "method to plan with")->capture_default_str();
  c_check
      ->add_option("--perception", check.perception,
                   "oracle | learned | learned-rgbd | learned-flat")
      ->capture_default_str();
  AddCompletionOption(*c_check, check.completion);
  AddViewOption(*c_check, check.view);
  AddBoxLayoutOption(*c_check, check.box_layout);
  AddUnknownObjectsOption(*c_check, check.unknown_objects);
  AddModelsOption(*c_check, check.models);
  AddExecNoiseOption(*c_check, check.exec_noise);
  AddScaleOption(*c_check, check.scale);
  c_check->add_option("--posedict", check.posedict, "pose dictionary directory");
  c_check->add_option("--jobs", check.jobs, "worker processes")->check(CLI::Range(1, 64));
  c_check->add_option("--junit", check.junit, "write JUnit XML here");
  c_check->add_flag("--no-timing", check.no_timing, "write 0 for timings (byte-identical output)");
  c_check->add_flag("--enforce-time", check.enforce_time,
                    "fail scenarios whose plan takes longer than their max_plan_ms");
  c_check->add_option("--planner-cmd", check.planner_cmd,
                      "plan with this external command (JSON lines, docs/protocol.md)");
  c_check
      ->add_option("--planner-timeout", check.planner_timeout, "seconds for the external planner")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 86400.0));

  simip::app::JudgeArgs judge;
  auto* c_judge = app.add_subcommand("judge", "re-judge a run from its recorded final state");
  AddCommon(c_judge, judge.common, "", kAssets | kQuiet);
  c_judge->add_option("RUN_DIR", judge.run_dir, "a folder written by simip run (run.json)")
      ->required();

  simip::app::BenchArgs bench;
  auto* c_bench = app.add_subcommand("bench", "many seeded random scenes x methods, closed loop");
  AddCommon(c_bench, bench.common, "out/bench");
  c_bench->add_option("--scenes", bench.scenes, "number of random scenes")
      ->check(CLI::Range(1, 1000000));
  c_bench->add_option("--methods", bench.methods, "comma-separated methods")->capture_default_str();
  c_bench->add_option("--jobs", bench.jobs, "worker processes")->check(CLI::Range(1, 64));
  c_bench
      ->add_option("--shard-index", bench.shard_index,
                   "this shard (default $SLURM_ARRAY_TASK_ID / $JOB_COMPLETION_INDEX)")
      ->check(CLI::Range(0, 100000));
  c_bench
      ->add_option("--num-shards", bench.num_shards,
                   "number of shards (default $SLURM_ARRAY_TASK_COUNT)")
      ->check(CLI::Range(1, 100000));
  AddScaleOption(*c_bench, bench.scale);
  c_bench
      ->add_option("--perception", bench.perception,
                   "oracle | learned | learned-rgbd | learned-flat")
      ->capture_default_str();
  AddCompletionOption(*c_bench, bench.completion, "; simip-nocompletion is always off");
  AddViewOption(*c_bench, bench.view);
  AddBoxLayoutOption(*c_bench, bench.box_layout);
  AddUnknownObjectsOption(*c_bench, bench.unknown_objects);
  AddLookOptions(*c_bench, bench.look.randomize, bench.look.shadows, bench.look.textures,
                 loop_kinds.c_str());
  AddModelsOption(*c_bench, bench.models);
  c_bench->add_option("--posedict", bench.posedict, "pose dictionary directory");
  c_bench->add_flag("--no-timing", bench.no_timing, "write 0 for timings (byte-identical output)");
  AddObjectsOption(*c_bench, bench.common);
  c_bench->add_option("--scene-set", bench.scene_set, "random | paper (plan lengths as Table III)")
      ->capture_default_str()
      ->check(CLI::IsMember({"random", "paper"}));
  c_bench->add_option("--folds", bench.folds, "disjoint test sets of --scenes scenes each")
      ->check(CLI::Range(1, 100));
  c_bench
      ->add_option("--random-repeats", bench.random_repeats,
                   "runs of the random baseline per scene (default 4 with --folds > 1, else 1)")
      ->check(CLI::Range(1, 100));
  AddExecNoiseOption(*c_bench, bench.exec_noise);
  c_bench->add_option("--exec-noise-sweep", bench.exec_noise_sweep,
                      "POS_MM,...: one bench per position noise (yaw noise POS/2 degrees)");
  c_bench->add_option("--planner-cmd", bench.planner_cmd,
                      "an external planner (JSON lines, docs/protocol.md) as method "
                      "--planner-name; alone unless --methods names others");
  c_bench->add_option("--planner-name", bench.planner_name, "method name of --planner-cmd")
      ->capture_default_str();
  c_bench
      ->add_option("--planner-timeout", bench.planner_timeout, "seconds for the external planner")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 86400.0));

  simip::app::MergeArgs merge;
  auto* c_merge = app.add_subcommand(
      "merge", "join bench shards (--out default out/bench) or dataset shards (--out required)");
  AddCommon(c_merge, merge.common, "", kOut | kQuiet);
  c_merge->add_option("DIR", merge.dirs, "shard output directories")->required();

  simip::app::GenerateArgs generate;
  auto* c_generate = app.add_subcommand("generate", "synthetic dataset: COCO, amodal, affordances");
  AddCommon(c_generate, generate.common, "");
  auto* o_scenes = c_generate
                       ->add_option("--scenes", generate.scenes,
                                    "number of scenes, each of --captures-per-scene captures")
                       ->check(CLI::Range(1, 10000000));
  c_generate
      ->add_option("--captures", generate.captures,
                   "exactly this many captures instead (the last scene may be cut short)")
      ->check(CLI::Range(1, 10000000))
      ->excludes(o_scenes);
  c_generate->add_option("--cameras", generate.cameras, "top | all")->capture_default_str();
  c_generate->add_option("--jobs", generate.jobs, "worker processes")->check(CLI::Range(1, 64));
  c_generate
      ->add_option("--shard-index", generate.shard_index,
                   "this shard (default $SLURM_ARRAY_TASK_ID / $JOB_COMPLETION_INDEX)")
      ->check(CLI::Range(0, 100000));
  c_generate
      ->add_option("--num-shards", generate.num_shards,
                   "number of shards (default $SLURM_ARRAY_TASK_COUNT)")
      ->check(CLI::Range(1, 100000));
  auto* o_split =
      c_generate->add_option("--split", generate.split, "splits: train,val,test or name:weight,…")
          ->capture_default_str();
  c_generate->add_option("--folds", generate.folds, "k folds instead of --split")
      ->check(CLI::Range(2, 100))
      ->excludes(o_split);
  static const std::string generate_kinds =
      std::string(
          "kinds drawn per capture and recorded per image: lighting, table, camera, "
          "noise, ") +
      kLookKinds + " (or all)";
  AddLookOptions(*c_generate, generate.randomize, generate.shadows, generate.textures,
                 generate_kinds.c_str());
  AddChannelsOption(*c_generate, generate.channels);
  AddScaleOption(*c_generate, generate.scale);
  c_generate
      ->add_option("--captures-per-scene,--episode-length", generate.episode_length,
                   "captures per scene: the settled scene, then one after each random action")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  AddObjectsOption(*c_generate, generate.common);
  c_generate->add_flag("--occluder-free", generate.occluder_free,
                       "also each occluded object's amodal mask and the top view without the "
                       "objects in front (completion ground truth)");
  c_generate
      ->add_option("--vis", generate.vis,
                   "colour previews (_vis.png) of the label images of the first N captures "
                   "(0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10000000));
  c_generate
      ->add_option("--png-compression", generate.png_compression,
                   "zlib level 0-9, libpng choosing a filter per row; -1: the fast path (the sub "
                   "filter, level 1, run-length matching; three times faster, same pixels)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 9));
  c_generate
      ->add_option("--format", generate.format,
                   "what to write: coco (images/, annotations.json), bop (bop/, as bop_toolkit "
                   "reads it) or coco,bop")
      ->capture_default_str();

  simip::app::VerifyArgs verify;
  auto* c_verify = app.add_subcommand("verify", "check a dataset against its manifest");
  AddCommon(c_verify, verify.common, "", kQuiet);
  c_verify->add_option("DIR", verify.dir, "dataset directory")->required();

  simip::app::AssetsArgs assets;
  auto* c_assets = app.add_subcommand("assets", "list the assets; check an asset file");
  AddCommon(c_assets, assets.common, "", kAssets);
  c_assets->add_flag("--json", assets.json,
                     "one JSON object per asset: name, class, mass_kg, file, shape");
  auto* c_assets_check = c_assets->add_subcommand(
      "check",
      "an asset file's size, watertightness, volume, mass, inertia, convex parts, "
      "cavity and warnings; exit 2 if it would break physics or labels");
  c_assets_check->add_option("FILE", assets.check, "an asset JSON file")->required();
  auto* c_assets_import = c_assets->add_subcommand(
      "import", "write DIR/NAME.json for a single-link URDF or a bare mesh (OBJ, PLY, STL, glTF)");
  c_assets_import->add_option("FILE", assets.import_file, "FILE.urdf or a mesh file")->required();
  c_assets_import->add_option("--out", assets.import.out_dir, "folder for the asset")
      ->required()
      ->type_name("DIR");
  c_assets_import->add_option("--name", assets.import.name,
                              "asset name (default: the URDF robot's name or the file's stem)");
  c_assets_import->add_option("--class", assets.import.cls,
                              "can, cup, plate, bowl, apple or cuboid (default: from the name)");
  c_assets_import->add_option("--unit", assets.import.unit, "a bare mesh's unit")
      ->check(CLI::IsMember({"m", "cm", "mm"}));
  c_assets_import
      ->add_option("--mass", assets.import.mass_kg,
                   "kg (default: the URDF's inertial mass, else 0.1)")
      ->check(CLI::Range(0.001, 50.0))
      ->type_name("KG");
  simip::app::DescribeArgs describe;
  auto* c_describe = app.add_subcommand("describe", "an asset's shape; a box's compartments");
  AddCommon(c_describe, describe.common, "", kAssets);
  c_describe->add_option("ASSET", describe.asset, "asset name, e.g. box_c")->required();
  c_describe->add_option("--picture", describe.picture,
                         "a box: write a top-down drawing of its numbered compartments (PNG)");

  simip::app::PosedictArgs posedict;
  auto* c_posedict = app.add_subcommand("posedict", "build the pose dictionary from renders");
  AddCommon(c_posedict, posedict.common, "out/posedict");
  c_posedict->add_flag("--force", posedict.force,
                       "allow --out to be the committed models/posedict (overwrites it)");

  simip::app::TrainArgs train;
  auto* c_train = app.add_subcommand(
      "train",
      "train the detector, the segmenter, the box segmenter, the IPM correction or the "
      "completion networks");
  AddCommon(c_train, train.common, "", kOut | kSeed | kQuiet);
  c_train
      ->add_option("NETWORK", train.network,
                   "detector | segmenter | box-segmenter | ipm | completion-mask | "
                   "completion-content")
      ->required()
      ->check(CLI::IsMember({"detector", "segmenter", "box-segmenter", "ipm", "completion-mask",
                             "completion-content"}));
  c_train->add_option("--data", train.data, "dataset folders (simip generate)")->required();
  c_train->add_option("--split", train.split, "split to train on")->capture_default_str();
  c_train->add_option("--epochs", train.epochs, "epochs")->check(CLI::Range(1, 10000));
  c_train
      ->add_option("--lr", train.lr,
                   "Adam's rate (x0.1 for the last quarter of the epochs); default: the "
                   "network's own (1e-3; 5e-4 for completion-content)")
      ->check(CLI::Range(1e-7, 1.0));
  c_train
      ->add_option("--hole-l2", train.hole_l2,
                   "completion-content: add this weight x each crop's mean squared error on "
                   "its hole to the loss (default 0: L1 only)")
      ->check(CLI::Range(0.0, 1e4));
  c_train
      ->add_option("--wrong-weight", train.wrong_weight,
                   "ipm: the L1 loss weighs 1 + this on the pixels the plain IPM gets wrong "
                   "(default 0: plain L1)")
      ->check(CLI::Range(0.0, 1e4));
  c_train->add_option("--crop", train.crop,
                      "completion-content: side of the square crop PCNet-C reads: 64 (default), "
                      "128, 192 or 256; kept in the weights, --init may hold another");
  c_train->add_option("--threads", train.threads, "torch threads")->check(CLI::Range(1, 64));
  c_train->add_option("--batch", train.batch, "batch size")->check(CLI::Range(1, 1024));
  c_train->add_option("--init", train.init, "fine-tune from these weights");
  c_train
      ->add_option("--view", train.view,
                   "detector/segmenters: train on the top render, the IPM top view or the "
                   "corrected IPM view (labels of the top view)")
      ->check(CLI::IsMember({"top", "ipm", "ipm-corrected"}))
      ->capture_default_str();
  c_train->add_option("--models", train.models,
                      "--view ipm-corrected: the folder with ipm_correction.pt");
  c_train->add_flag("--image-coords", train.coords,
                    "segmenters: also read each crop pixel's position in the image (CoordConv; "
                    "for views whose errors depend on where an object stands)");

  simip::app::EvalArgs eval;
  auto* c_eval = app.add_subcommand("eval", "perception metrics (Table II) on a dataset split");
  AddCommon(c_eval, eval.common, "out/eval", kOut | kQuiet);
  c_eval
      ->add_option(
          "WHAT", eval.what,
          "perception (Table II) | ipm (PSNR/SSIM of IPM views) | completion (L1/L2, mask IoU)")
      ->check(CLI::IsMember({"perception", "ipm", "completion"}))
      ->capture_default_str();
  c_eval->add_option("--data", eval.data, "dataset folder")->required();
  c_eval->add_option("--models", eval.models,
                     "folder with detector.pt, segmenter.pt and box_segmenter.pt");
  c_eval->add_option("--split", eval.split, "split")->capture_default_str();
  c_eval->add_option("--perception", eval.perception, "learned | learned-rgbd")
      ->capture_default_str();
  AddUnknownObjectsOption(*c_eval, eval.unknown_objects);
  c_eval->add_option("--threads", eval.threads, "torch threads")->check(CLI::Range(1, 64));
  c_eval
      ->add_option("--timed-images", eval.timed_images,
                   "perception: time the planner's whole parse on the first N images (0: none; "
                   "the metrics never depend on it)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000000));
  c_eval
      ->add_option("--view", eval.view,
                   "perception: what the networks see — the top render, the IPM top view or "
                   "the corrected IPM view (ipm_correction.pt of --models)")
      ->check(CLI::IsMember({"top", "ipm", "ipm-corrected"}))
      ->capture_default_str();

  if (argc > 1 && argv[1][0] != '-') {
    try {
      app.get_subcommand(argv[1]);
    } catch (const CLI::OptionNotFound&) {
      std::fprintf(stderr, "error: unknown command '%s' (simip --help lists the commands)\n",
                   argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }

  try {
    // Scenes that name their asset folders ("assets") bring them along.
    if (*c_render) simip::app::UseSceneAssets({render.scene});
    if (*c_plan) simip::app::UseSceneAssets({plan.scene});
    if (*c_run) simip::app::UseSceneAssets({run.scene});
    if (*c_execute) simip::app::UseSceneAssets({execute.scene});
    if (*c_check) simip::app::UseSceneAssets(check.paths);
    if (*c_render) return simip::app::RunRender(render);
    if (*c_self) return simip::app::RunSelfcheck(selfcheck);
    if (*c_plan) return simip::app::RunPlan(plan);
    if (*c_run) return simip::app::RunRun(run);
    if (*c_execute) return simip::app::RunRun(execute);
    if (*c_judge) return simip::app::RunJudge(judge);
    if (*c_check) return simip::app::RunCheck(check);
    if (*c_bench) {
      bench.methods_given = c_bench->get_option("--methods")->count() > 0;
      return simip::app::RunBenchCommand(bench);
    }
    if (*c_merge) return simip::app::RunMerge(merge);
    if (*c_posedict) return simip::app::RunPosedict(posedict);
    if (*c_generate) return simip::app::RunGenerate(generate);
    if (*c_verify) return simip::app::RunVerify(verify);
    if (*c_assets) return simip::app::RunAssets(assets);
    if (*c_describe) return simip::app::RunDescribe(describe);
    if (*c_train) return simip::app::RunTrain(train);
    if (*c_eval)
      return eval.what == "ipm"          ? simip::app::RunEvalIpm(eval)
             : eval.what == "completion" ? simip::app::RunEvalCompletion(eval)
                                         : simip::app::RunEval(eval);
  } catch (const simip::InputError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "error: %s\n", p.ToString().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
