#include "app/cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "core/errors.h"
#include "loop/bench.h"

namespace simip::app {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

namespace {

std::vector<std::string>& SceneDirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

}  // namespace

std::vector<std::string> ScenarioFiles(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> mine;
      for (const auto& e : fs::recursive_directory_iterator(p, ec)) {
        if (e.is_regular_file() && e.path().extension() == ".json")
          mine.push_back(e.path().string());
      }
      std::sort(mine.begin(), mine.end());
      files.insert(files.end(), mine.begin(), mine.end());
    } else if (fs::is_regular_file(p, ec)) {
      files.push_back(p);
    } else {
      throw InputError(p, 0, "", "no such file or directory");
    }
  }
  return files;
}

void UseSceneAssets(const std::vector<std::string>& paths) {
  std::vector<std::string> files;
  try {
    files = ScenarioFiles(paths);
  } catch (const InputError&) {
    return;  // the command itself reports the missing path
  }
  auto& dirs = SceneDirs();
  for (const auto& f : files) {
    for (const auto& d : sim::SceneAssetDirs(f)) {
      if (std::find(dirs.begin(), dirs.end(), d) == dirs.end()) dirs.push_back(d);
    }
  }
}

std::string CommonOptions::AssetDirs() const {
  std::string dirs;
  std::vector<std::string> all = assets;
  all.insert(all.end(), SceneDirs().begin(), SceneDirs().end());
  for (const auto& d : all) {
    if (!dirs.empty()) dirs += ':';
    dirs += d;
  }
  return dirs;
}

const sim::AssetCatalogue& Catalogue(const CommonOptions& o) {
  if (o.assets.empty() && SceneDirs().empty()) return sim::AssetCatalogue::Default();
  static std::unique_ptr<sim::AssetCatalogue> custom;
  if (!custom) {
    custom =
        std::make_unique<sim::AssetCatalogue>(sim::AssetCatalogue::WithUserDirs(o.AssetDirs()));
  }
  return *custom;
}

sim::SceneSpec SceneFromArgs(const CommonOptions& o, const std::string& scene_path,
                             bool random_scene) {
  if (random_scene) {
    sim::RandomSceneOptions r;
    if (!o.objects.empty()) r.objects = sim::ParseObjectList(o.objects, Catalogue(o));
    return sim::RandomScene(o.seed, Catalogue(o), r);
  }
  if (scene_path.empty())
    throw InputError("SCENE", 0, "", "a scene file or --random-scene is required");
  if (auto id = loop::ParseBenchSceneId(scene_path)) {
    return loop::BenchScene(id->seed, id->index, Catalogue(o), id->set);
  }
  return sim::LoadScene(scene_path, Catalogue(o));
}

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (*end != '\0' || x < 0 || x > 1000000) {
    throw InputError(name, 0, "", std::string("not a non-negative integer: '") + v + "'");
  }
  return static_cast<int>(x);
}

void ResolveShard(int index_flag, int count_flag, int* index, int* count) {
  *index = index_flag >= 0 ? index_flag
                           : EnvInt("SLURM_ARRAY_TASK_ID", EnvInt("JOB_COMPLETION_INDEX", 0));
  *count = count_flag > 0 ? count_flag : std::max(1, EnvInt("SLURM_ARRAY_TASK_COUNT", 1));
  if (*index >= *count) {
    throw InputError(
        "--shard-index", 0, "",
        std::to_string(*index) + " is not below --num-shards " + std::to_string(*count));
  }
}

Progress::Progress(std::string what, int total, bool quiet)
    : what_(std::move(what)), total_(total), enabled_(!quiet && isatty(STDERR_FILENO)) {}

void Progress::Tick(int done) {
  if (!enabled_) return;
  const int width = 30;
  const int filled = total_ > 0 ? width * done / total_ : width;
  std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d", what_.c_str(), filled,
               "##############################", width - filled, "", done, total_);
  std::fflush(stderr);
}

void Progress::Done() {
  if (enabled_) std::fprintf(stderr, "\n");
}

std::pair<double, double> ParseNoise(const std::string& flag, const std::string& v) {
  if (v.empty()) return {0.0, 0.0};
  const size_t comma = v.find(',');
  double a = 0, b = 0;
  try {
    size_t used = 0;
    a = std::stod(v.substr(0, comma), &used);
    if (used != v.substr(0, comma).size()) throw std::invalid_argument(v);
    if (comma != std::string::npos) {
      b = std::stod(v.substr(comma + 1), &used);
      if (used != v.substr(comma + 1).size()) throw std::invalid_argument(v);
    }
  } catch (const std::exception&) {
    throw InputError(flag, 0, "", "expected POS_MM,YAW_DEG (e.g. 2,1), got '" + v + "'");
  }
  if (!std::isfinite(a) || !std::isfinite(b) || a < 0 || b < 0 || a > 100 || b > 90) {
    throw InputError(flag, 0, "", "noise must be in [0, 100] mm and [0, 90] degrees: '" + v + "'");
  }
  return {a, b};
}

sim::Randomize ParseRenderRandomize(const std::string& list, const std::string& textures,
                                    bool distractors_ok) {
  sim::Randomize r = sim::Randomize::Parse(list);
  const std::vector<std::string> items = SplitList(list);
  auto named = [&](const char* k) {
    return std::find(items.begin(), items.end(), k) != items.end();
  };
  if (named("all")) {
    // `all` is every kind this command draws; a kind named explicitly is judged below.
    r.camera = named("camera");
    r.noise = named("noise");
    r.distractors = distractors_ok || named("distractors");
  }
  for (const auto& [on, kind] : {std::pair{r.camera, "camera"}, std::pair{r.noise, "noise"}}) {
    if (on) {
      throw InputError("--randomize", 0, "",
                       std::string("'") + kind +
                           "' is generate's (it records the draw per capture); this command "
                           "draws the others");
    }
  }
  if (r.distractors && !distractors_ok) {
    throw InputError("--randomize", 0, "",
                     "'distractors' changes the scene: render and generate add them");
  }
  if (!textures.empty() && !r.look.textures && !r.look.background) {
    throw InputError("--textures", 0, "",
                     "textures are drawn by --randomize textures (or background)");
  }
  return r;
}

}  // namespace simip::app
