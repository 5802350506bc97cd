#include "planner/pose_dictionary.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/errors.h"
#include "core/image_codecs.h"
#include "core/io.h"
#include "core/json_doc.h"

namespace simip::planner {
namespace {

constexpr double kUnoccludedRatio = 0.98;
// Depth PNGs hold 0.1 mm units.
constexpr double kDepthScale = 10000.0;

std::string PoseName(bool vertical) { return vertical ? "vertical" : "horizontal"; }

}  // namespace

bool PoseDictionary::AddObservation(const View& view, int object_id, const std::string& name,
                                    ObjectClass cls, bool vertical) {
  if (view.instance.empty()) return false;
  if (Find(name, vertical)) return false;
  const cv::Mat visible = view.instance == object_id;
  const int visible_px = cv::countNonZero(visible);
  if (visible_px == 0) return false;
  cv::Mat amodal = visible;
  if (auto it = view.amodal.find(object_id); it != view.amodal.end() && !it->second.empty()) {
    amodal = it->second;
  }
  const int amodal_px = cv::countNonZero(amodal);
  if (visible_px < kUnoccludedRatio * amodal_px) return false;
  const cv::Rect box = cv::boundingRect(visible);
  PoseEntry e;
  e.name = name;
  e.cls = cls;
  e.vertical = vertical;
  Appearance& a = e.appearance;
  a.mask = visible(box).clone();
  a.rgb = cv::Mat::zeros(box.size(), CV_8UC3);
  view.rgb(box).copyTo(a.rgb, a.mask);
  a.affordance = cv::Mat::zeros(box.size(), CV_8UC1);
  if (!view.affordance.empty()) view.affordance(box).copyTo(a.affordance, a.mask);
  a.depth = cv::Mat::zeros(box.size(), CV_32FC1);
  if (!view.depth.empty()) view.depth(box).copyTo(a.depth, a.mask);
  e.tl = box.tl();
  e.model = SurfaceModel::FromPatch(a, e.tl, view.camera, 0.0, e.cls, nullptr);
  Put(std::move(e));
  return true;
}

void PoseDictionary::Put(PoseEntry entry) {
  auto key = std::make_pair(entry.name, entry.vertical);
  entries_[key] = std::move(entry);
}

const PoseEntry* PoseDictionary::Find(const std::string& name, bool vertical) const {
  auto it = entries_.find({name, vertical});
  return it == entries_.end() ? nullptr : &it->second;
}

std::vector<const PoseEntry*> PoseDictionary::Entries() const {
  std::vector<const PoseEntry*> out;
  for (const auto& [k, e] : entries_) out.push_back(&e);
  return out;
}

void PoseDictionary::Save(const std::string& dir) const {
  Json index;
  index["format"] = "simip-posedict/1";
  index["entries"] = Json::array();
  for (const auto& [key, e] : entries_) {
    const std::string stem = e.name + "_" + PoseName(e.vertical);
    const Appearance& a = e.appearance;
    cv::Mat depth16;
    a.depth.convertTo(depth16, CV_16UC1, kDepthScale);
    WritePngAtomic(dir + "/" + stem + "_rgb.png", a.rgb);
    WritePngAtomic(dir + "/" + stem + "_mask.png", a.mask);
    WritePngAtomic(dir + "/" + stem + "_affordance.png", a.affordance);
    WritePngAtomic(dir + "/" + stem + "_depth.png", depth16);
    Json j;
    j["name"] = e.name;
    j["class"] = ClassName(e.cls);
    j["pose"] = PoseName(e.vertical);
    j["width"] = a.mask.cols;
    j["height"] = a.mask.rows;
    j["rgb"] = stem + "_rgb.png";
    j["mask"] = stem + "_mask.png";
    j["affordance"] = stem + "_affordance.png";
    j["depth"] = stem + "_depth.png";
    if (e.tl.x >= 0) j["tl"] = {e.tl.x, e.tl.y};
    index["entries"].push_back(j);
  }
  WriteJsonAtomic(dir + "/posedict.json", index);
}

PoseDictionary PoseDictionary::Load(const std::string& dir) {
  const std::string file = dir + "/posedict.json";
  const JsonNode root = LoadJsonFile(file);
  ProblemList problems;
  JsonObjectReader top(root, file, "", problems);
  if (!top.ok()) problems.ThrowIfAny();
  const auto format = top.String("format", true);
  if (format && *format != "simip-posedict/1") {
    top.Problem("format", "expected \"simip-posedict/1\", got \"" + *format + "\"");
  }
  const JsonNode* entries = top.Node("entries", true, JsonNode::Type::kArray);
  top.Finish();
  PoseDictionary dict;
  if (entries) {
    for (size_t i = 0; i < entries->items.size(); ++i) {
      const JsonNode& n = entries->items[i];
      const std::string ctx = "entries[" + std::to_string(i) + "]";
      JsonObjectReader r(n, file, ctx, problems);
      if (!r.ok()) continue;
      const auto name = r.String("name", true);
      const auto cls = r.String("class", true);
      const auto pose = r.String("pose", true);
      const auto w = r.Int("width", true, 1, 100000);
      const auto h = r.Int("height", true, 1, 100000);
      std::map<std::string, std::string> files;
      for (const char* k : {"rgb", "mask", "affordance", "depth"}) {
        if (auto f = r.String(k, true)) files[k] = *f;
      }
      PoseEntry e;
      if (r.Has("tl")) {
        if (auto tl = r.Numbers("tl", false, 2, 0, 100000)) {
          e.tl = cv::Point(static_cast<int>((*tl)[0]), static_cast<int>((*tl)[1]));
        }
      }
      if (cls) {
        try {
          e.cls = RegisterClass(*cls);  // a built-in class or a user's
        } catch (const InputError& err) {
          r.Problem("class", err.problems().front().what);
        }
      }
      if (pose && *pose != "horizontal" && *pose != "vertical") {
        r.Problem("pose", "expected \"horizontal\" or \"vertical\", got \"" + *pose + "\"");
      }
      r.Finish();
      if (!name || !pose || !w || !h || files.size() != 4) continue;
      e.name = *name;
      e.vertical = *pose == "vertical";
      if (dict.Find(e.name, e.vertical)) {
        r.Problem("name", "duplicate entry for " + e.name + " " + *pose);
        continue;
      }
      bool ok = true;
      auto load = [&](const std::string& key, int flags, int type) {
        const std::string path = dir + "/" + files[key];
        cv::Mat m;
        if (std::filesystem::exists(path)) m = ReadImageFile(path, flags);
        if (m.empty()) {
          r.Problem(key, "cannot read image " + path);
          ok = false;
        } else if (m.type() != type || m.cols != *w || m.rows != *h) {
          r.Problem(key, path + ": expected " + std::to_string(*w) + "x" + std::to_string(*h) +
                             " image of the right type");
          ok = false;
        }
        return m;
      };
      Appearance& a = e.appearance;
      a.rgb = load("rgb", cv::IMREAD_COLOR, CV_8UC3);
      a.mask = load("mask", cv::IMREAD_GRAYSCALE, CV_8UC1);
      a.affordance = load("affordance", cv::IMREAD_GRAYSCALE, CV_8UC1);
      cv::Mat d16 = load("depth", cv::IMREAD_UNCHANGED, CV_16UC1);
      if (!ok) continue;
      d16.convertTo(a.depth, CV_32FC1, 1.0 / kDepthScale);
      // The dictionary is seen with the default top camera at the stored resolution.
      if (e.tl.x >= 0) {
        e.model = SurfaceModel::FromPatch(a, e.tl, CameraRig::Default().top, 0.0, e.cls, nullptr);
      }
      dict.Put(std::move(e));
    }
  }
  problems.ThrowIfAny();
  return dict;
}

}  // namespace simip::planner
