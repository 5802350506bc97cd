#pragma once

#include <string>
#include <vector>

#include "app/cli_common.h"
#include "sim/assets/import.h"

namespace simip::app {

struct RenderArgs {
  CommonOptions common;
  std::string scene;
  bool random_scene = false;
  bool top_only = false;
  bool randomize_appearance = false;  ///< the same as randomize = "lighting,table"
  std::string randomize;              ///< generate's kinds but camera and noise
  std::string shadows = "off";        ///< on | off
  std::string textures;               ///< --textures DIR
  std::string channels;               ///< --channels normals,nocs
  double scale = 1.0;
};
/// `simip render`: settle, render every camera, write images and labels.json. Returns the
/// exit status.
int RunRender(const RenderArgs& args);

struct AssetsArgs {
  CommonOptions common;
  bool json = false;
  std::string check;        ///< `simip assets check FILE`
  std::string import_file;  ///< `simip assets import FILE`
  sim::ImportOptions import;
};
/// `simip assets`: one line per asset (name, class, shape and size).
int RunAssets(const AssetsArgs& args);

struct DescribeArgs {
  CommonOptions common;
  std::string asset;
  std::string picture;  ///< a box: write a top-down drawing of its compartments here (PNG)
};
/// `simip describe ASSET`: an asset's shape, and a box's compartments with their sizes.
int RunDescribe(const DescribeArgs& args);

struct SelfcheckArgs {
  CommonOptions common;
};
int RunSelfcheck(const SelfcheckArgs& args);

}  // namespace simip::app

namespace simip::app {

/// Directory of the pose dictionary: $SIMIP_POSEDICT or the source tree's models/posedict.
std::string DefaultPosedictDir();

struct PlanArgs {
  CommonOptions common;
  std::string scene;
  bool random_scene = false;
  std::string search = "dfs";
  std::string completion = "on";  ///< learned | oracle | off | on (perception_factory.h)
  std::string perception = "oracle";
  std::string view = "top";             ///< top | ipm | ipm-corrected (loop/planner_view.h)
  std::string box_layout = "on";        ///< on | off (PerceptionOptions::box_layout)
  std::string unknown_objects = "off";  ///< on | off (PerceptionOptions::unknown_objects)
  std::string posedict;
  bool no_timing = false;
  std::string models;  ///< learned weights folder (default DefaultModelsDir())
  std::string rgb;     ///< plan from this picture alone (with `camera`), no scene
  std::string camera;  ///< camera JSON (K, X_WC, width, height) or a labels.json
};
int RunPlan(const PlanArgs& args);

/// The look of a closed loop's renders (run, bench): --randomize, --shadows, --textures.
struct LookArgs {
  std::string randomize;
  std::string shadows = "off";
  std::string textures;
};

struct RunArgs {
  CommonOptions common;
  LookArgs look;
  std::string scene;
  bool random_scene = false;
  std::string method = "simip";
  bool replan = false;
  std::string completion = "on";
  std::string perception = "oracle";
  std::string view = "top";             ///< top | ipm | ipm-corrected (loop/planner_view.h)
  std::string box_layout = "on";        ///< on | off (PerceptionOptions::box_layout)
  std::string unknown_objects = "off";  ///< on | off (PerceptionOptions::unknown_objects)
  std::string posedict;
  bool no_timing = false;
  bool check_expect = false;
  double scale = 1.0;       ///< resolution scale of the cameras
  std::string models;       ///< learned weights folder (default DefaultModelsDir())
  std::string exec_noise;   ///< "POS_MM,YAW_DEG"
  std::string planner_cmd;  ///< plan with this external command instead (docs/protocol.md)
  double planner_timeout = 60;
  std::string plan_file;  ///< simip execute: run this plan.json
};
int RunRun(const RunArgs& args);

struct CheckArgs {
  CommonOptions common;
  std::vector<std::string> paths;
  std::string method = "simip";
  std::string perception = "oracle";
  std::string completion = "on";  ///< as `run`'s
  std::string view = "top";
  std::string box_layout = "on";
  std::string unknown_objects = "off";
  std::string exec_noise;  ///< "POS_MM,YAW_DEG"
  std::string models;      ///< learned weights folder (default DefaultModelsDir())
  double scale = 1.0;      ///< resolution scale of the cameras
  std::string posedict;
  int jobs = 1;
  std::string junit;
  bool no_timing = false;
  bool enforce_time = false;
  std::string planner_cmd;
  double planner_timeout = 60;
};
/// `simip check PATH…`: every scenario under the paths planned, executed and judged against
/// its `expect` block; 0 all hold, 1 one does not, 2 bad input (the others still run).
int RunCheck(const CheckArgs& args);

struct JudgeArgs {
  CommonOptions common;
  std::string run_dir;
};
/// `simip judge RUN_DIR`: re-judges a run from its recorded final state; exit 1 when the
/// re-judged verdict disagrees with the recorded one.
int RunJudge(const JudgeArgs& args);

struct BenchArgs {
  CommonOptions common;
  LookArgs look;
  int scenes = 240;
  std::string methods = "simip,simip-replan,random";
  int jobs = 1;
  int shard_index = -1;
  int num_shards = -1;
  double scale = 1.0;
  std::string posedict;
  bool no_timing = false;
  std::string perception = "oracle";
  std::string view = "top";             ///< top | ipm | ipm-corrected (loop/planner_view.h)
  std::string box_layout = "on";        ///< on | off (PerceptionOptions::box_layout)
  std::string unknown_objects = "off";  ///< on | off (PerceptionOptions::unknown_objects)
  std::string completion = "on";        ///< learned | oracle | on (simip-nocompletion: off)
  std::string scene_set = "random";
  int folds = 1;
  int random_repeats = -1;  ///< -1: 4 with --folds > 1 (the paper's protocol), else 1
  std::string exec_noise;
  std::string exec_noise_sweep;
  std::string planner_cmd;
  std::string planner_name = "external";
  double planner_timeout = 60;
  bool methods_given = false;  ///< --methods was on the command line
  std::string models;          ///< learned weights folder (default DefaultModelsDir())
};
int RunBenchCommand(const BenchArgs& args);

struct MergeArgs {
  CommonOptions common;
  std::vector<std::string> dirs;
};
int RunMerge(const MergeArgs& args);

struct PosedictArgs {
  CommonOptions common;
  bool force = false;
};
int RunPosedict(const PosedictArgs& args);

}  // namespace simip::app

namespace simip::app {

struct GenerateArgs {
  CommonOptions common;
  int scenes = 0;    ///< --scenes N: N scenes of --captures-per-scene captures each
  int captures = 0;  ///< --captures N: exactly N captures (the last scene may be cut short)
  std::string cameras = "top";
  int jobs = 1;
  int shard_index = -1;
  int num_shards = -1;
  std::string split = "train,val,test";
  int folds = 0;
  std::string randomize;
  std::string shadows = "off";  ///< on | off
  std::string textures;         ///< --textures DIR
  std::string channels;         ///< --channels normals,nocs
  double scale = 1.0;
  int episode_length = 6;
  int png_compression = -1;  ///< kFastPng
  bool occluder_free = false;
  int vis = 8;
  std::string format = "coco";  ///< --format coco,bop
};
/// `simip generate`: a synthetic COCO dataset (README "Datasets").
int RunGenerate(const GenerateArgs& args);

struct VerifyArgs {
  CommonOptions common;
  std::string dir;
};
/// `simip verify DIR`: checks the manifest hashes; 1 if a file is missing or corrupt.
int RunVerify(const VerifyArgs& args);

}  // namespace simip::app

namespace simip::app {

/// Directory of the learned perception's weights: $SIMIP_MODELS or the source tree's
/// models/learned.
std::string DefaultModelsDir();

struct TrainArgs {
  CommonOptions common;
  std::string network;            ///< detector | segmenter | box-segmenter | ipm
  std::vector<std::string> data;  ///< dataset folders (comma-separated or repeated)
  std::string init;               ///< start from these weights (fine-tuning)
  std::string view = "top";       ///< detector/segmenters: top | ipm | ipm-corrected
  std::string models;             ///< ipm-corrected: the folder with ipm_correction.pt
  bool coords = false;            ///< segmenters: read image coordinates too
  std::string split = "train";
  int epochs = 10;
  double lr = 0;            ///< 0: the network's own rate
  double hole_l2 = 0;       ///< completion-content: weight of an L2 term on the hole
  double wrong_weight = 0;  ///< ipm: extra L1 weight where the plain IPM is wrong
  int crop = 0;             ///< completion-content: crop side (0: kCompSize)
  int threads = 1;
  int batch = 16;
};
/// `simip train detector|segmenter --out FILE.pt`: trains one network; checkpoint every epoch
/// in FILE.pt.ckpt, and the same command resumes from it.
int RunTrain(const TrainArgs& args);

struct EvalArgs {
  CommonOptions common;
  std::string what = "perception";  ///< perception | ipm
  std::string data;
  std::string models;
  std::string split = "test";
  std::string perception = "learned";
  std::string view = "top";             ///< perception: top | ipm | ipm-corrected
  std::string unknown_objects = "off";  ///< on | off (PerceptionOptions::unknown_objects)
  int threads = 1;
  int timed_images = 30;  ///< perception: the first N images also get a timed whole parse
};
/// `simip eval`: the paper's Table II metrics (metrics.json) and COCO results (detections.json).
int RunEval(const EvalArgs& args);
/// `simip eval ipm`: PSNR and SSIM of plain and corrected IPM views (ipm_metrics.json).
int RunEvalIpm(const EvalArgs& args);
/// `simip eval completion`: L1/L2 and mask IoU of the learned completion against the exact
/// truth of `simip generate --occluder-free` (completion_metrics.json).
int RunEvalCompletion(const EvalArgs& args);

}  // namespace simip::app
