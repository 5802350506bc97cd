#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/io.h"
#include "sim/physics/world.h"
#include "sim/render/renderer.h"

namespace simip::sim {

/// Dataset format written into generate.json and manifest.json.
inline constexpr const char* kDatasetFormat = "simip-dataset/1";

/// What to randomise per capture (recorded per image).
struct Randomize {
  bool lighting = false;  ///< light direction, ambient, diffuse
  bool table = false;     ///< table colour
  bool camera = false;    ///< camera pose jitter (±1°, ±5 mm)
  bool noise = false;     ///< Gaussian sensor noise on RGB (σ 1–6 levels) and depth (σ 1 mm)
  /// 1–4 objects of class `distractor` per scene, on the table beside or between the task's
  /// (procedural shapes and the catalogue's distractor assets); labelled, never moved.
  bool distractors = false;
  LookKinds look;  ///< the dataset look's kinds (textures, materials, shadows, …)

  /// From `--randomize`'s comma-separated kinds (`all`: every kind). Throws InputError on an
  /// unknown kind, naming the known ones.
  static Randomize Parse(const std::string& list);
  /// The kinds that are on, in the order `--randomize` lists them.
  std::vector<std::string> Names() const;
  /// The appearance these kinds draw from `seed`: lighting and table from Appearance::Random,
  /// the rest the default's.
  Appearance AppearanceOf(uint64_t seed) const;
  /// The dataset look these kinds draw from `seed` for a state's objects, with `shadows` as its
  /// default; off (the flat look) when neither a look kind nor `shadows` asks for it.
  Look LookOf(const std::vector<BodyState>& states, bool shadows, uint64_t seed,
              const TextureSet& textures) const;
};

/// A named part of the dataset and its weight (episodes are drawn by weight).
struct SplitDef {
  std::string name;
  double weight = 1;
};

/// Everything that determines the dataset's bytes (written to generate.json). Shard and job
/// settings are not part of it: every sharding produces the same dataset.
struct DatasetSpec {
  int captures = 0;  ///< number of captures: `--scenes N` × episode_length, or `--captures N`
  uint64_t seed = 0;
  bool all_cameras = false;  ///< top only, or top + side0…3
  int episode_length = 6;    ///< `--captures-per-scene`: captures per scene (scene + L−1 actions)
  std::vector<SplitDef> splits = {{"train", 0.8}, {"val", 0.1}, {"test", 0.1}};
  int folds = 0;  ///< > 0: splits are fold0…fold{k−1} with equal weights
  Randomize randomize;
  /// `--shadows on`: the dataset look with the key light's shadows in every capture (also the
  /// look's default where `--randomize shadows` does not draw it).
  bool shadows = false;
  /// `--textures DIR`: every randomised texture comes from the images of DIR (else the
  /// built-in procedural set).
  std::string textures_dir;
  /// `--channels`: geometry channels written beside the labels ("normals", "nocs"), in that
  /// order.
  std::vector<std::string> channels;
  double scale = 1.0;        ///< camera resolution scale
  int png_compression = -1;  ///< zlib level of every PNG; -1: kFastPng (core/image_codecs.h)
  /// `--occluder-free`: for every object another hides part of in the top view, its amodal mask
  /// and the top view rendered without the other objects (the exact truth for completion).
  bool occluder_free = false;
  /// `--objects`: the objects every episode's scene is drawn from (ParseObjectList); empty: the
  /// bundled objects.
  std::vector<std::string> objects;
  /// `--vis N`: colour previews (`<id>_{depth,instance,class,affordance}_vis.png`) of the label
  /// images of captures 0…N−1, which look black in a viewer.
  int vis = 8;
  /// The class names of ids 1…n (class.png, COCO categories) when the assets name classes of
  /// their own; empty: the built-in classes. GenerateDataset fills it from the catalogue.
  std::vector<std::string> classes;
  /// `--format`: what is written, in this order: "coco" (images/, annotations.json) and/or
  /// "bop" (bop/, sim/dataset/bop.h).
  std::vector<std::string> formats = {"coco"};

  Json ToJson() const;
  static DatasetSpec FromJson(const Json& j, const std::string& file);
  /// `simip generate …` flags that reproduce this dataset (recorded in the manifest).
  std::string CommandLine() const;
  /// The splits' names: fold0…fold{k−1} with folds, else those of `splits`.
  std::vector<std::string> SplitNames() const;
  int episodes() const { return (captures + episode_length - 1) / episode_length; }
  bool Writes(const std::string& format) const;
};

/// The formats `--format` knows, in the order DatasetSpec::formats keeps them.
inline const std::vector<std::string> kDatasetOutputFormats = {"coco", "bop"};

struct GenerateOptions {
  std::string out;
  DatasetSpec spec;
  int jobs = 1;
  int shard_index = 0;  ///< this shard takes the episodes e ≡ shard_index (mod num_shards)
  int num_shards = 1;
  bool quiet = false;
  std::string assets_dir;  ///< empty = bundled catalogue
};

struct GenerateResult {
  int done_now = 0;  ///< captures rendered and written by this call
  int skipped = 0;   ///< captures of this shard that were already there (resume)
  int repaired = 0;  ///< captures made again because a file of theirs was missing or damaged
  double seconds = 0;
  bool merged = false;  ///< annotations.json and manifest.json written (single shard)
  /// What the user should know and may change (a split with no scene); nothing is refused.
  std::vector<std::string> warnings;
};

/// The scene episode `episode` of `generate --seed seed` starts from (before it settles).
SceneSpec EpisodeScene(uint64_t seed, int episode, const AssetCatalogue& catalogue,
                       const std::vector<std::string>& objects = {});

/// The split an episode belongs to (deterministic in the seed; a whole episode is in one).
std::string EpisodeSplit(const DatasetSpec& spec, int episode);

/// Generates this shard's captures into `out`: `images/<split>/<id>_{rgb,depth,instance,
/// class,affordance}.png` (with `occluder_free`, `<id>_amodal<inst>.png` and
/// `<id>_free<inst>.png` of the occluded objects) and one annotation fragment per capture
/// `fragments/<id>.json`,
/// each written atomically after its images, and `generate.json`. With "bop" in the formats,
/// also the BOP images and models under `bop/` (sim/dataset/bop.h; without "coco", no
/// images/). Captures whose fragment exists are kept (resume). Capture c is position c mod L
/// of episode c / L: the episode's random scene settles and is captured, then each further
/// capture follows one random action (ExecuteAction) and a settle. With one shard,
/// MergeDataset({out}, out) follows.
/// Throws InputError if `out` holds a dataset of a different spec.
/// With jobs > 1 the workers are fork()ed processes: call it from a process that has not
/// rendered yet (Mesa's worker threads do not survive a fork).
GenerateResult GenerateDataset(const GenerateOptions& options);

/// True if `dir` looks like a dataset directory (has fragments/ or generate.json).
bool IsDatasetDir(const std::string& dir);

/// Joins shard directories (or one directory several shards wrote into) into `out`: copies
/// images and fragments (checking their hashes), writes annotations.json (COCO), the BOP
/// scenes' JSON files, models and camera.json (with "bop") and manifest.json. Throws
/// InputError if a capture is missing or the shards disagree.
/// The result is byte-identical to a single-process GenerateDataset.
void MergeDataset(const std::vector<std::string>& dirs, const std::string& out, bool quiet = true);

struct VerifyReport {
  int files = 0;
  std::vector<std::string> missing;
  std::vector<std::string> corrupt;  ///< hash or size differs
  std::vector<std::string> extra;    ///< files present but not in the manifest (not an error)
  bool ok() const { return missing.empty() && corrupt.empty(); }
};

/// Checks every file of `dir/manifest.json` (sha256 and size). Throws InputError if the
/// manifest is missing or malformed.
VerifyReport VerifyDataset(const std::string& dir);

}  // namespace simip::sim
