// What a dataset is: its spec (generate.json), the randomisation kinds and the split of each
// episode.
#include <algorithm>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/io.h"
#include "core/rng.h"
#include "sim/dataset/generator.h"

namespace simip::sim {

/// The salt of the split draws (EpisodeSplit), beside generator.cc's of scenes and actions.
constexpr uint64_t kSplitSalt = 0x5B1175;

namespace {

/// `--randomize`'s kinds in the order it lists them, each with its flag.
std::vector<std::pair<const char*, bool Randomize::*>> BaseKinds() {
  return {{"lighting", &Randomize::lighting},
          {"table", &Randomize::table},
          {"camera", &Randomize::camera},
          {"noise", &Randomize::noise},
          {"distractors", &Randomize::distractors}};
}
std::vector<std::pair<const char*, bool LookKinds::*>> LookKindList() {
  return {{"textures", &LookKinds::textures}, {"materials", &LookKinds::materials},
          {"shadows", &LookKinds::shadows},   {"background", &LookKinds::background},
          {"blur", &LookKinds::blur},         {"exposure", &LookKinds::exposure},
          {"jpeg", &LookKinds::jpeg}};
}

}  // namespace

Randomize Randomize::Parse(const std::string& list) {
  Randomize r;
  std::string known;
  for (const auto& [name, flag] : BaseKinds()) known += std::string(name) + ", ";
  for (const auto& [name, flag] : LookKindList()) known += std::string(name) + ", ";
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    const std::string item = list.substr(start, end - start);
    start = end + 1;
    if (item.empty()) continue;
    bool found = item == "all";
    for (const auto& [name, flag] : BaseKinds()) {
      if (item == name || item == "all") r.*flag = found = true;
    }
    for (const auto& [name, flag] : LookKindList()) {
      if (item == name || item == "all") r.look.*flag = found = true;
    }
    if (!found) throw InputError("--randomize", 0, "", "unknown '" + item + "' (" + known + "all)");
  }
  return r;
}

std::vector<std::string> Randomize::Names() const {
  std::vector<std::string> out;
  for (const auto& [name, flag] : BaseKinds()) {
    if (this->*flag) out.emplace_back(name);
  }
  for (const auto& [name, flag] : LookKindList()) {
    if (look.*flag) out.emplace_back(name);
  }
  return out;
}

Appearance Randomize::AppearanceOf(uint64_t seed) const {
  Appearance a;
  const Appearance drawn = Appearance::Random(seed);
  if (lighting) {
    a.light_dir_W = drawn.light_dir_W;
    a.ambient = drawn.ambient;
    a.diffuse = drawn.diffuse;
  }
  if (table) a.table_color = drawn.table_color;
  return a;
}

Look Randomize::LookOf(const std::vector<BodyState>& states, bool shadows, uint64_t seed,
                       const TextureSet& textures) const {
  if (!shadows && !look.any()) return {};
  Look base;
  base.shadows = shadows;
  std::vector<int> ids;
  int box = 0;
  for (const BodyState& s : states) {
    ids.push_back(s.id);
    if (s.is_box) box = s.id;
  }
  return DrawLook(look, base, Rng::Derive(seed, 0x100C), textures, ids, box);
}

Json DatasetSpec::ToJson() const {
  Json j;
  j["format"] = kDatasetFormat;
  j["captures"] = captures;
  j["scenes"] = episodes();
  j["seed"] = seed;
  j["cameras"] = all_cameras ? "all" : "top";
  j["episode_length"] = episode_length;
  Json s = Json::array();
  for (const auto& d : splits) s.push_back({{"name", d.name}, {"weight", d.weight}});
  j["splits"] = s;
  j["folds"] = folds;
  j["randomize"] = {{"lighting", randomize.lighting},
                    {"table", randomize.table},
                    {"camera", randomize.camera},
                    {"noise", randomize.noise}};
  // The look's kinds only when on: a dataset without them keeps its generate.json bytes.
  for (const std::string& k : randomize.Names()) {
    if (!j["randomize"].contains(k)) j["randomize"][k] = true;
  }
  if (shadows) j["shadows"] = true;
  if (!channels.empty()) j["channels"] = channels;
  if (!textures_dir.empty()) j["textures"] = textures_dir;
  j["scale"] = scale;
  j["png_compression"] = png_compression;
  if (occluder_free) j["occluder_free"] = true;
  if (!objects.empty()) j["objects"] = objects;
  j["vis"] = vis;
  if (!classes.empty()) j["classes"] = classes;
  if (formats != std::vector<std::string>{"coco"}) j["formats"] = formats;
  return j;
}

DatasetSpec DatasetSpec::FromJson(const Json& j, const std::string& file) {
  try {
    DatasetSpec s;
    if (j.at("format").get<std::string>() != kDatasetFormat) {
      throw InputError(file, 0, "format", "not " + std::string(kDatasetFormat));
    }
    s.captures = j.at("captures").get<int>();
    s.seed = j.at("seed").get<uint64_t>();
    s.all_cameras = j.at("cameras").get<std::string>() == "all";
    s.episode_length = j.at("episode_length").get<int>();
    s.splits.clear();
    for (const auto& d : j.at("splits")) {
      s.splits.push_back({d.at("name").get<std::string>(), d.at("weight").get<double>()});
    }
    s.folds = j.at("folds").get<int>();
    const Json& r = j.at("randomize");
    std::string kinds;
    for (const auto& [k, on] : r.items()) {
      if (on.get<bool>()) kinds += "," + k;
    }
    s.randomize = Randomize::Parse(kinds);
    s.shadows = j.value("shadows", false);
    if (j.contains("channels")) s.channels = j.at("channels").get<std::vector<std::string>>();
    s.textures_dir = j.value("textures", std::string());
    s.scale = j.at("scale").get<double>();
    s.png_compression = j.at("png_compression").get<int>();
    s.occluder_free = j.value("occluder_free", false);
    s.vis = j.value("vis", 0);  // (datasets from before `--vis` have no previews)
    if (j.contains("objects")) s.objects = j.at("objects").get<std::vector<std::string>>();
    if (j.contains("classes")) {
      s.classes = j.at("classes").get<std::vector<std::string>>();
      for (const auto& c : s.classes) RegisterClass(c);  // (InputError for a bad name)
    }
    if (j.contains("formats")) s.formats = j.at("formats").get<std::vector<std::string>>();
    if (s.formats.empty()) throw InputError(file, 0, "formats", "no format");
    for (const std::string& f : s.formats) {
      if (std::count(kDatasetOutputFormats.begin(), kDatasetOutputFormats.end(), f) != 1) {
        throw InputError(file, 0, "formats", "unknown format '" + f + "'");
      }
    }
    return s;
  } catch (const Json::exception& e) {
    throw InputError(file, 0, "", std::string("malformed dataset spec: ") + e.what());
  }
}

std::string DatasetSpec::CommandLine() const {
  std::ostringstream c;
  c << "simip generate ";
  if (captures % episode_length == 0) {
    c << "--scenes " << episodes();
  } else {
    c << "--captures " << captures;
  }
  c << " --seed " << seed << " --cameras " << (all_cameras ? "all" : "top");
  if (folds > 0) {
    c << " --folds " << folds;
  } else {
    c << " --split ";
    for (size_t i = 0; i < splits.size(); ++i) {
      c << (i ? "," : "") << splits[i].name << ":" << Json(splits[i].weight).dump();
    }
  }
  const std::vector<std::string> kinds = randomize.Names();
  for (size_t i = 0; i < kinds.size(); ++i) c << (i ? "," : " --randomize ") << kinds[i];
  if (shadows) c << " --shadows on";
  for (size_t i = 0; i < channels.size(); ++i) c << (i ? "," : " --channels ") << channels[i];
  if (!textures_dir.empty()) c << " --textures " << textures_dir;
  c << " --captures-per-scene " << episode_length << " --scale " << Json(scale).dump()
    << " --png-compression " << png_compression;
  if (occluder_free) c << " --occluder-free";
  c << " --vis " << vis;
  if (!objects.empty()) {
    // Runs of one asset as asset*N, in order.
    c << " --objects ";
    for (size_t i = 0; i < objects.size();) {
      size_t j = i;
      while (j < objects.size() && objects[j] == objects[i]) ++j;
      c << (i ? "," : "") << objects[i];
      if (j - i > 1) c << "*" << (j - i);
      i = j;
    }
  }
  if (formats != std::vector<std::string>{"coco"}) {
    c << " --format ";
    for (size_t i = 0; i < formats.size(); ++i) c << (i ? "," : "") << formats[i];
  }
  return c.str();
}

bool DatasetSpec::Writes(const std::string& format) const {
  return std::find(formats.begin(), formats.end(), format) != formats.end();
}

std::vector<std::string> DatasetSpec::SplitNames() const {
  std::vector<std::string> names;
  for (int k = 0; k < folds; ++k) names.push_back("fold" + std::to_string(k));
  if (folds <= 0) {
    for (const auto& sp : splits) names.push_back(sp.name);
  }
  return names;
}

std::string EpisodeSplit(const DatasetSpec& spec, int episode) {
  const uint64_t salt = Rng::Derive(spec.seed, kSplitSalt);
  if (spec.folds > 0) {
    // Each block of `folds` consecutive episodes is a permutation of the folds: balanced.
    const int k = spec.folds;
    std::vector<int> perm(static_cast<size_t>(k));
    for (int i = 0; i < k; ++i) perm[i] = i;
    Rng rng(Rng::Derive(salt, static_cast<uint64_t>(episode / k)));
    rng.Shuffle(perm);
    return "fold" + std::to_string(perm[episode % k]);
  }
  double total = 0;
  for (const auto& s : spec.splits) total += s.weight;
  Rng rng(Rng::Derive(salt, static_cast<uint64_t>(episode)));
  const double u = rng.Uniform() * total;
  double acc = 0;
  for (const auto& s : spec.splits) {
    acc += s.weight;
    if (u < acc) return s.name;
  }
  return spec.splits.back().name;
}

}  // namespace simip::sim
