// simip generate / verify: synthetic datasets (sim/dataset).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "app/commands.h"
#include "core/errors.h"
#include "sim/dataset/generator.h"
#include "sim/render/capture.h"

namespace simip::app {
namespace {

/// `train,val,test` (weights 0.8/0.1/0.1), or `name:weight,…`, or names with equal weights.
std::vector<sim::SplitDef> ParseSplits(const std::string& arg) {
  std::vector<sim::SplitDef> out;
  ProblemList problems;
  for (const std::string& item : SplitList(arg)) {
    sim::SplitDef d;
    const size_t colon = item.find(':');
    d.name = item.substr(0, colon);
    if (colon != std::string::npos) {
      char* end = nullptr;
      const std::string w = item.substr(colon + 1);
      d.weight = std::strtod(w.c_str(), &end);
      if (w.empty() || *end != '\0' || !(d.weight > 0) || d.weight > 1e6) {
        problems.Add("--split", 0, "", "bad weight '" + w + "' (a positive number)");
      }
    }
    const bool ok_name =
        !d.name.empty() && d.name.size() <= 32 &&
        d.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") == std::string::npos;
    if (!ok_name) problems.Add("--split", 0, "", "bad split name '" + d.name + "' ([a-z0-9_-]+)");
    for (const auto& o : out) {
      if (o.name == d.name) problems.Add("--split", 0, "", "split '" + d.name + "' given twice");
    }
    out.push_back(d);
  }
  if (out.empty()) problems.Add("--split", 0, "", "no split given");
  problems.ThrowIfAny();
  if (arg.find(':') == std::string::npos && out.size() == 3 && out[0].name == "train" &&
      out[1].name == "val" && out[2].name == "test") {
    out[0].weight = 0.8;
    out[1].weight = 0.1;
    out[2].weight = 0.1;
  }
  return out;
}

/// `coco`, `bop` or both, comma-separated, in DatasetSpec::formats' order.
std::vector<std::string> ParseFormats(const std::string& arg) {
  std::vector<std::string> given = SplitList(arg), out;
  for (const std::string& f : given) {
    if (!f.empty() &&
        std::count(sim::kDatasetOutputFormats.begin(), sim::kDatasetOutputFormats.end(), f) == 0) {
      throw InputError("--format", 0, "", "unknown format '" + f + "' (coco, bop or coco,bop)");
    }
  }
  for (const std::string& f : sim::kDatasetOutputFormats) {
    if (std::count(given.begin(), given.end(), f)) out.push_back(f);
  }
  if (out.empty()) throw InputError("--format", 0, "", "no format given (coco, bop or coco,bop)");
  return out;
}

}  // namespace

int RunGenerate(const GenerateArgs& args) {
  if (args.common.out.empty()) throw InputError("--out", 0, "", "an output directory is required");
  if (args.cameras != "top" && args.cameras != "all") {
    throw InputError("--cameras", 0, "", "expected top or all, got '" + args.cameras + "'");
  }
  sim::GenerateOptions o;
  o.out = args.common.out;
  o.quiet = args.common.quiet;
  o.assets_dir = args.common.AssetDirs();
  o.jobs = args.jobs;
  sim::DatasetSpec& s = o.spec;
  if ((args.scenes > 0) == (args.captures > 0)) {
    throw InputError("--scenes", 0, "",
                     "give --scenes N (scenes of --captures-per-scene captures) or --captures N");
  }
  s.captures = args.scenes > 0 ? args.scenes * args.episode_length : args.captures;
  s.seed = args.common.seed;
  s.all_cameras = args.cameras == "all";
  s.episode_length = args.episode_length;
  s.scale = args.scale;
  s.png_compression = args.png_compression;
  s.occluder_free = args.occluder_free;
  s.vis = args.vis;
  s.formats = ParseFormats(args.format);
  if (!args.common.objects.empty())
    s.objects = sim::ParseObjectList(args.common.objects, Catalogue(args.common));
  s.randomize = sim::Randomize::Parse(args.randomize);
  s.shadows = args.shadows == "on";
  s.textures_dir = args.textures;
  {
    sim::RenderFlags flags;
    sim::ParseChannels(args.channels, &flags);  // (InputError on an unknown name)
    if (flags.normals) s.channels.push_back("normals");
    if (flags.nocs) s.channels.push_back("nocs");
  }
  if (!s.textures_dir.empty() && !s.randomize.look.textures && !s.randomize.look.background) {
    throw InputError("--textures", 0, "",
                     "textures are drawn by --randomize textures (or background)");
  }
  if (args.folds > 0) {
    s.folds = args.folds;
    s.splits.clear();
    for (int k = 0; k < args.folds; ++k) s.splits.push_back({"fold" + std::to_string(k), 1.0});
  } else {
    s.splits = ParseSplits(args.split);
  }
  ResolveShard(args.shard_index, args.num_shards, &o.shard_index, &o.num_shards);
  const sim::GenerateResult r = sim::GenerateDataset(o);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (r.repaired) {
    std::fprintf(stderr,
                 "repaired: %d captures had a missing or damaged file and were made again\n",
                 r.repaired);
  }
  if (!o.quiet) {
    const double rate = r.seconds > 0 ? r.done_now / r.seconds : 0;
    std::printf("%d captures in %.1f s (%.2f captures/s, %d jobs)%s\n", r.done_now, r.seconds, rate,
                o.jobs,
                r.skipped ? (", " + std::to_string(r.skipped) + " already there").c_str() : "");
    if (r.merged) {
      std::printf("dataset in %s: %smanifest.json%s\n", o.out.c_str(),
                  s.Writes("coco") ? "annotations.json, images/, " : "",
                  s.Writes("bop") ? ", bop/" : "");
    } else {
      std::printf("shard %d/%d written to %s; join with `simip merge DIR… --out OUT`\n",
                  o.shard_index, o.num_shards, o.out.c_str());
    }
  }
  return 0;
}

int RunVerify(const VerifyArgs& args) {
  const sim::VerifyReport r = sim::VerifyDataset(args.dir);
  for (const auto& f : r.missing) std::printf("missing: %s\n", f.c_str());
  for (const auto& f : r.corrupt) std::printf("corrupt: %s\n", f.c_str());
  if (!args.common.quiet) {
    for (const auto& f : r.extra) std::printf("not in manifest: %s\n", f.c_str());
    std::printf("%d files: %zu missing, %zu corrupt, %zu not in the manifest\n", r.files,
                r.missing.size(), r.corrupt.size(), r.extra.size());
  }
  return r.ok() ? 0 : 1;
}

}  // namespace simip::app
