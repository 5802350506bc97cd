#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sim/dataset/generator.h"
#include "sim/spec/scene_spec.h"

namespace simip::app {

/// Options every command shares.
struct CommonOptions {
  std::string out;
  uint64_t seed = 0;
  bool quiet = false;
  std::vector<std::string> assets;  ///< --assets DIR (repeatable): the user's asset folders
  std::string objects;              ///< --objects jar*3,mug: what random scenes are drawn from
  /// The folders colon-separated, as worker options carry them.
  std::string AssetDirs() const;
};

/// "a,b,c" → {"a", "b", "c"} (empty items kept).
std::vector<std::string> SplitList(const std::string& s);

/// `--randomize` of a command that renders (render, run, bench): the kinds generate draws that
/// apply to one render; `all` is every such kind. camera and noise are refused (generate's: it
/// records them per capture), and distractors unless `distractors_ok`; `textures` (--textures)
/// needs a texture kind. Throws InputError.
sim::Randomize ParseRenderRandomize(const std::string& list, const std::string& textures,
                                    bool distractors_ok);

/// The .json files of `paths`: files as given, folders searched recursively (sorted). Throws
/// InputError for a path that does not exist.
std::vector<std::string> ScenarioFiles(const std::vector<std::string>& paths);

/// Adds the asset folders the scene files (or the scenes under folders) name in "assets"; call
/// before the first Catalogue().
void UseSceneAssets(const std::vector<std::string>& paths);

/// The catalogue named by --assets, or the bundled one.
const sim::AssetCatalogue& Catalogue(const CommonOptions& o);

/// SCENE file, a bench scene id (paper:1:223 re-creates bench scene 223 of seed 1), or a
/// random scene for --random-scene with the seed.
sim::SceneSpec SceneFromArgs(const CommonOptions& o, const std::string& scene_path,
                             bool random_scene);

/// `--exec-noise POS_MM,YAW_DEG` → the two numbers (both ≥ 0, finite); empty → 0, 0. Throws
/// InputError naming `flag`.
std::pair<double, double> ParseNoise(const std::string& flag, const std::string& v);

/// A non-negative integer from the environment (`fallback` when unset or empty); throws
/// InputError naming the variable when it is not one.
int EnvInt(const char* name, int fallback);

/// This process's shard: the flags when given (≥ 0 / > 0), else SLURM_ARRAY_TASK_ID or
/// JOB_COMPLETION_INDEX and SLURM_ARRAY_TASK_COUNT. Throws InputError if index ≥ count.
void ResolveShard(int index_flag, int count_flag, int* index, int* count);

/// Progress line on stderr, only when stderr is a terminal and not --quiet.
class Progress {
 public:
  Progress(std::string what, int total, bool quiet);
  void Tick(int done);
  void Done();

 private:
  std::string what_;
  int total_;
  bool enabled_;
};

}  // namespace simip::app
