// simip merge and verify: shards of one dataset into one folder, and a folder against its
// manifest.
#include <LinearMath/btScalar.h>

#include <Eigen/Core>
#include <algorithm>
#include <filesystem>
#include <map>
#include <opencv2/core/version.hpp>
#include <set>

#include "core/errors.h"
#include "core/io.h"
#include "core/sha256.h"
#include "sim/dataset/bop.h"
#include "sim/dataset/coco.h"
#include "sim/dataset/dataset_folder.h"
#include "sim/dataset/generator.h"

namespace simip::sim {

namespace fs = std::filesystem;

void MergeDataset(const std::vector<std::string>& dirs, const std::string& out, bool) {
  if (dirs.empty()) throw InputError("DIR", 0, "", "no dataset directory given");
  std::optional<DatasetSpec> spec;
  std::string spec_from;
  for (const auto& d : dirs) {
    const std::string f = d + "/generate.json";
    if (!fs::exists(f)) throw InputError(f, 0, "", "not a dataset shard (no generate.json)");
    DatasetSpec s = DatasetSpec::FromJson(ReadJsonFile(f), f);
    if (!spec) {
      spec = s;
      spec_from = f;
    } else if (s.ToJson() != spec->ToJson()) {
      throw InputError(f, 0, "", "generated with other arguments than " + spec_from);
    }
  }
  // Where each capture's fragment is.
  std::vector<int> source(static_cast<size_t>(spec->captures), -1);
  std::vector<int> missing;
  for (int c = 0; c < spec->captures; ++c) {
    for (size_t d = 0; d < dirs.size() && source[c] < 0; ++d) {
      if (fs::exists(FragmentPath(dirs[d], c))) source[c] = static_cast<int>(d);
    }
    if (source[c] < 0) missing.push_back(c);
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) {
      list += ' ';  // not `" " + id`: GCC 12 warns -Wrestrict (a false positive) on that
      list += CaptureId(missing[i]);
    }
    throw InputError(dirs[0], 0, "fragments",
                     std::to_string(missing.size()) + " of " + std::to_string(spec->captures) +
                         " captures missing (" + list.substr(1) +
                         (missing.size() > 10 ? " …" : "") + "); run their shards again");
  }
  MakeDirs(out + "/fragments");
  WriteJsonAtomic(out + "/generate.json", spec->ToJson());
  std::vector<std::pair<std::string, std::pair<std::string, uint64_t>>> files;
  {
    const std::string gj = spec->ToJson().dump(2) + "\n";
    Sha256 h;
    h.Update(gj);
    files.push_back({"generate.json", {h.HexDigest(), gj.size()}});
  }
  const auto write_listed = [&](const std::string& rel, const std::string& bytes) {
    WriteFileAtomic(out + "/" + rel, bytes);
    files.push_back({rel, {Sha256Hex(bytes), bytes.size()}});
  };
  const bool bop = spec->Writes("bop");
  if (bop) {
    for (const auto& [rel, bytes] : BopDatasetFiles(dirs, CameraRig::Default(spec->scale).top)) {
      write_listed(rel, bytes);
    }
  }
  std::vector<Json> bop_scene;  // the BOP entries of the episode being merged
  int64_t n_bop_images = 0;

  AtomicStream ann(out + "/annotations.json");
  const std::string ann_tmp2 = out + "/annotations.json.part2.tmp." + std::to_string(::getpid());
  std::ofstream part2(ann_tmp2, std::ios::binary | std::ios::trunc);
  Json info;
  info["description"] = "simip synthetic tabletop dataset";
  info["version"] = kDatasetFormat;
  info["command"] = spec->CommandLine();
  ann.Write("{\n\"info\": " + info.dump() + ",\n\"licenses\": [],\n\"categories\": " +
            CocoCategories(spec->classes).dump() + ",\n\"images\": [\n");
  int64_t n_images = 0, n_annotations = 0;
  std::map<std::string, int64_t> split_images;
  // One COCO file per split besides the combined one (detectron2, mmdet): images and
  // annotations collected per split. Ids are dense (1…n in capture order) in every file.
  struct SplitCoco {
    std::string images, annotations;
    int64_t n_images = 0, n_annotations = 0;
  };
  std::map<std::string, SplitCoco> per_split;
  for (const std::string& name : spec->SplitNames()) per_split[name];  // empty ones too
  for (int c = 0; c < spec->captures; ++c) {
    const std::string& src = dirs[static_cast<size_t>(source[c])];
    const bool copy = !SameDir(src, out);
    const std::string frag_path = FragmentPath(src, c);
    const std::string frag_text = ReadFile(frag_path);
    Json frag;
    try {
      frag = Json::parse(frag_text);
    } catch (const Json::exception& e) {
      throw InputError(frag_path, 0, "", std::string("malformed fragment: ") + e.what());
    }
    for (const auto& f : frag.at("files")) {
      const std::string rel = f.at("path").get<std::string>();
      const std::string sha = f.at("sha256").get<std::string>();
      if (copy) {
        const std::string bytes = ReadFile(src + "/" + rel);
        Sha256 h;
        h.Update(bytes);
        if (h.HexDigest() != sha)
          throw InputError(src + "/" + rel, 0, "", "corrupt (sha256 differs from its fragment)");
        WriteFileAtomic(out + "/" + rel, bytes);
      }
      files.push_back({rel, {sha, f.at("bytes").get<uint64_t>()}});
    }
    if (copy) WriteFileAtomic(FragmentPath(out, c), frag_text);
    {
      Sha256 h;
      h.Update(frag_text);
      files.push_back({"fragments/" + CaptureId(c) + ".json", {h.HexDigest(), frag_text.size()}});
    }
    const std::string split = frag.at("split").get<std::string>();
    SplitCoco& sc = per_split[split];
    std::map<int64_t, int64_t> dense;  // the fragment's image id → its place in the dataset
    for (Json im : frag.at("images")) {
      dense[im.at("id").get<int64_t>()] = n_images + 1;
      im["id"] = n_images + 1;
      ann.Write((n_images++ ? ",\n" : "") + im.dump());
      sc.images += (sc.n_images++ ? ",\n" : "") + im.dump();
      ++split_images[split];
    }
    for (Json a : frag.at("annotations")) {
      const auto it = dense.find(a.at("image_id").get<int64_t>());
      if (it == dense.end()) throw InputError(frag_path, 0, "annotations", "unknown image_id");
      a["image_id"] = it->second;
      a["id"] = n_annotations + 1;
      part2 << (n_annotations++ ? ",\n" : "") << a.dump();
      sc.annotations += (sc.n_annotations++ ? ",\n" : "") + a.dump();
    }
    if (bop) {
      for (const Json& e : frag.at("bop")) bop_scene.push_back(e);
      if ((c + 1) % spec->episode_length == 0 || c + 1 == spec->captures) {
        const int scene = frag.at("episode").get<int>();
        for (const auto& [rel, bytes] : BopSceneFiles(split, scene, bop_scene)) {
          write_listed(rel, bytes);
        }
        n_bop_images += static_cast<int64_t>(bop_scene.size());
        bop_scene.clear();
      }
    }
  }
  part2.close();
  ann.Write("\n],\n\"annotations\": [\n");
  {
    std::ifstream in(ann_tmp2, std::ios::binary);
    std::string buf(1 << 16, '\0');
    while (in) {
      in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      if (in.gcount() > 0)
        ann.Write(std::string_view(buf.data(), static_cast<size_t>(in.gcount())));
    }
  }
  std::remove(ann_tmp2.c_str());
  ann.Write("\n]\n}\n");
  const uint64_t ann_bytes = ann.bytes();
  if (spec->Writes("coco")) {
    files.push_back({"annotations.json", {ann.Commit(), ann_bytes}});
  } else {
    ann.Abort();
    per_split.clear();  // (no COCO file at all)
  }
  for (const auto& [split, sc] : per_split) {
    const std::string text =
        "{\n\"info\": " + info.dump() +
        ",\n\"licenses\": [],\n\"categories\": " + CocoCategories(spec->classes).dump() +
        ",\n\"images\": [\n" + sc.images + "\n],\n\"annotations\": [\n" + sc.annotations +
        "\n]\n}\n";
    const std::string rel = "annotations/" + split + ".json";
    WriteFileAtomic(out + "/" + rel, text);
    Sha256 h;
    h.Update(text);
    files.push_back({rel, {h.HexDigest(), text.size()}});
  }
  std::sort(files.begin(), files.end());

  Json m;
  m["format"] = kDatasetFormat;
  m["command"] = spec->CommandLine();
  m["seed"] = spec->seed;
  m["versions"] = {
      {"simip", kSimipVersion},
      {"opencv", CV_VERSION},
      {"bullet", BT_BULLET_VERSION},
      {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                    "." + std::to_string(EIGEN_MINOR_VERSION)}};
  m["spec"] = spec->ToJson();
  Json splits = Json::object();
  for (const auto& [k, v] : split_images) splits[k] = v;
  m["counts"] = {{"captures", spec->captures}, {"episodes", spec->episodes()},
                 {"images", n_images},         {"annotations", n_annotations},
                 {"images_by_split", splits},  {"files", files.size()}};
  if (bop) m["counts"]["bop_images"] = n_bop_images;
  Json fl = Json::array();
  for (const auto& [path, v] : files) {
    fl.push_back({{"path", path}, {"sha256", v.first}, {"bytes", v.second}});
  }
  m["files"] = fl;
  WriteJsonAtomic(out + "/manifest.json", m);
}

VerifyReport VerifyDataset(const std::string& dir) {
  const std::string mf = dir + "/manifest.json";
  const Json m = ReadJsonFile(mf);
  VerifyReport r;
  std::map<std::string, bool> listed;
  try {
    for (const auto& f : m.at("files")) {
      const std::string rel = f.at("path").get<std::string>();
      listed[rel] = true;
      ++r.files;
      const std::string path = dir + "/" + rel;
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) {
        r.missing.push_back(rel);
        continue;
      }
      uint64_t bytes = 0;
      const std::string sha = Sha256File(path, &bytes);
      if (sha != f.at("sha256").get<std::string>() || bytes != f.at("bytes").get<uint64_t>()) {
        r.corrupt.push_back(rel);
      }
    }
  } catch (const Json::exception& e) {
    throw InputError(mf, 0, "files", std::string("malformed manifest: ") + e.what());
  }
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file()) continue;
    const std::string rel = fs::relative(it->path(), dir).generic_string();
    if (rel != "manifest.json" && !listed.count(rel)) r.extra.push_back(rel);
  }
  std::sort(r.extra.begin(), r.extra.end());
  return r;
}
}  // namespace simip::sim
