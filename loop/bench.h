#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "loop/closed_loop.h"

namespace simip::loop {

struct BenchOptions {
  std::string out;
  int scenes = 240;
  uint64_t seed = 0;
  std::vector<Method> methods;
  int jobs = 1;
  int shard_index = 0;
  int num_shards = 1;
  double scale = 1.0;
  bool timing = true;
  bool quiet = false;
  int samples = 4;                    ///< scenes whose images go into the report
  std::string posedict_dir;           ///< pose dictionary directory
  std::string assets_dir;             ///< empty = bundled
  std::string scene_set = "random";   ///< random | paper (docs/judge.md)
  std::vector<std::string> objects;   ///< `--objects` for the random set (ParseObjectList)
  int folds = 1;                      ///< disjoint test sets of `scenes` scenes each
  int random_repeats = 1;             ///< runs of the `random` method per scene (paper: 4)
  std::string perception = "oracle";  ///< oracle | learned | learned-rgbd
  std::string completion = "on";      ///< learned | oracle | on (LoopOptions::completion)
  std::string view = "top";           ///< top | ipm | ipm-corrected
  bool box_layout = true;             ///< PerceptionOptions::box_layout
  bool unknown_objects = false;       ///< PerceptionOptions::unknown_objects
  sim::Randomize look;                ///< LoopOptions::look (drawn per scene)
  bool look_shadows = false;          ///< LoopOptions::look_shadows
  std::string look_textures;          ///< LoopOptions::look_textures
  std::string models_dir;             ///< learned weights
  double noise_pos_mm = 0;            ///< --exec-noise
  double noise_yaw_deg = 0;
  /// --planner-cmd: the method named `planner_name` plans through this command (docs/protocol.md)
  std::string planner_cmd;
  std::string planner_name = "external";
  double planner_timeout_s = 60;
};

/// The bench scene of global index `g` (fold g / scenes): `random` — RandomScene redrawn until
/// the independent packability check (sim::CheckPackable) accepts it; `paper` — the number of
/// groups outside drawn so that plan lengths follow the paper's Table III (sim::PaperScene).
/// Never filtered by any planner's model.
/// `objects` (ParseObjectList) draws the random set from those; the paper set ignores it.
sim::SceneSpec BenchScene(uint64_t seed, int g, const sim::AssetCatalogue& catalogue,
                          const std::string& scene_set = "random",
                          const std::vector<std::string>& objects = {});

/// A bench scene named as in run.json's "scene": SET:SEED:INDEX (SET = paper | random).
struct BenchSceneId {
  std::string set;
  uint64_t seed = 0;
  int index = 0;
};

/// The id `s` names, or nullopt when `s` is an existing file or not of that form. Throws
/// InputError for "paper:…"/"random:…" with a malformed seed or index.
std::optional<BenchSceneId> ParseBenchSceneId(const std::string& s);

/// Hash of everything that decides a bench run's bytes: scene set, seed, scenes per fold,
/// scale, execution noise, the asset files, the pose dictionary and the binary's version.
std::string BenchOptionsHash(const BenchOptions& options);

/// 95% Wilson score interval of k successes in n trials, as fractions.
std::pair<double, double> WilsonInterval(int k, int n);

/// Runs this shard's scenes × methods in `jobs` worker processes; every run lands in
/// `out/runs/<index>_<method>.json` (written atomically, so an interrupted bench can be merged
/// or resumed: existing run files are kept). With one shard the results are aggregated into
/// `out/` at once; otherwise run `simip merge`. Returns the number of runs done now.
int RunBench(const BenchOptions& options);

/// Aggregates run files (any order) into results.json (docs/outputs.md).
Json AggregateRuns(const std::vector<Json>& runs, uint64_t seed, int scenes,
                   const std::vector<std::string>& method_order, int folds = 1);
/// results.md: the paper's Table III (success by plan length) and Table IV (success by step)
/// for imagined and executed success, per method, and failure classes.
std::string ResultsMarkdown(const Json& results);

/// Reads `dir/runs/*.json` of every dir, aggregates and writes results.json, results.md,
/// success_by_length.png, fidelity_by_step.png and report.html into `out`.
void MergeBench(const std::vector<std::string>& dirs, const std::string& out);

/// success_by_length.png / fidelity_by_step.png.
cv::Mat PlotSuccessByLength(const Json& results);
cv::Mat PlotFidelityByStep(const Json& results);
/// One self-contained HTML page: tables, plots and sample plans beside their executions
/// (images embedded as data URIs).
std::string ReportHtml(const Json& results, const std::string& markdown,
                       const std::vector<std::string>& sample_dirs);

/// One run as a self-contained page: outcome, the symbolic plan, imagined steps beside the
/// executed ones (images of `dir` embedded).
std::string RunReportHtml(const Json& run, const std::string& dir);

}  // namespace simip::loop
