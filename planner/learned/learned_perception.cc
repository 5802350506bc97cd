#include "planner/learned/learned_perception.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "core/errors.h"
#include "planner/box_layout.h"
#include "planner/model_depth.h"

namespace simip::planner::learned {

// The weakest detection that counts as evidence of an object of an unknown class.
constexpr float kUnknownFloor = 0.05f;
namespace {

float BoxIou(const cv::Rect2f& a, const cv::Rect2f& b) {
  const float inter = (a & b).area();
  const float uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.f;
}

// Compartment numbers: connected components of the box's place-on pixels (≥ min_px), numbered
// by image position, row by row (rows of 60 px), left to right.
int LabelCompartments(const cv::Mat& instance, const cv::Mat& affordance, int box_id,
                      cv::Mat* part) {
  *part = cv::Mat::zeros(instance.size(), CV_8UC1);
  if (box_id == 0) return 0;
  cv::Mat floor = (instance == box_id) & ((affordance & kPlaceOn) != 0);
  cv::morphologyEx(floor, floor, cv::MORPH_OPEN, cv::Mat::ones(3, 3, CV_8UC1));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(floor, labels, stats, centroids, 4, CV_32S);
  struct Comp {
    int label;
    double cx, cy;
  };
  std::vector<Comp> comps;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < 600) continue;
    comps.push_back({i, centroids.at<double>(i, 0), centroids.at<double>(i, 1)});
  }
  std::sort(comps.begin(), comps.end(), [](const Comp& a, const Comp& b) {
    const int ra = static_cast<int>(a.cy / 60), rb = static_cast<int>(b.cy / 60);
    return ra != rb ? ra < rb : a.cx < b.cx;
  });
  if (comps.size() > 250) comps.resize(250);
  std::vector<uchar> lut(static_cast<size_t>(n), 0);
  for (size_t k = 0; k < comps.size(); ++k)
    lut[static_cast<size_t>(comps[k].label)] = static_cast<uchar>(k + 1);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uchar* p = part->ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) p[x] = lut[static_cast<size_t>(l[x])];
  }
  return static_cast<int>(comps.size());
}

}  // namespace

LearnedModels::LearnedModels(const std::string& dir, int threads, bool unknown_objects)
    : unknown_objects_(unknown_objects) {
  SetTorchThreads(threads);
  if (!std::filesystem::is_directory(dir)) {
    throw InputError(dir, 0, "",
                     "models folder missing (expected detector.pt, segmenter.pt and "
                     "box_segmenter.pt)");
  }
  detector_ = std::make_shared<const Detector>(dir + "/detector.pt");
  segmenter_ = std::make_shared<const Segmenter>(dir + "/segmenter.pt");
  box_segmenter_ = std::make_shared<const Segmenter>(dir + "/box_segmenter.pt", true);
}

const std::vector<ObjectClass>& LearnedModels::classes() const { return detector_->classes(); }

LearnedOutput LearnedModels::Run(const cv::Mat& bgr, float min_score, float keep_score) const {
  LearnedOutput o;
  const float floor = unknown_objects_ ? std::min(min_score, kUnknownFloor) : min_score;
  std::vector<Detection> all = detector_->Detect(bgr, floor, 100);
  for (const Detection& d : all) {
    if (d.score >= min_score) o.detections.push_back(d);
  }
  // Objects of classes the weights do not know (see the header): split, weak evidence.
  std::vector<size_t> unknown;  // indices into o.detections
  {
    std::vector<bool> used(all.size(), false);
    for (size_t i = 0; i < all.size() && unknown_objects_; ++i) {
      const Detection& d = all[i];
      if (used[i] || d.score >= keep_score || d.cls == ObjectClass::kBox) continue;
      bool near_known = false;
      for (const Detection& k : all) {
        near_known = near_known || (k.score >= keep_score && BoxIou(k.bbox, d.bbox) > 0.3f);
      }
      if (near_known) continue;
      std::map<ObjectClass, float> per_class;
      for (size_t j = i; j < all.size(); ++j) {
        if (used[j] || all[j].cls == ObjectClass::kBox || BoxIou(all[j].bbox, d.bbox) <= 0.5f)
          continue;
        used[j] = true;
        per_class[all[j].cls] = std::max(per_class[all[j].cls], all[j].score);
      }
      float evidence = 0;
      for (const auto& [c, score] : per_class) evidence += score;
      if (per_class.size() < 2 || evidence < keep_score) continue;
      size_t at = o.detections.size();
      for (size_t k = 0; k < o.detections.size(); ++k) {
        if (o.detections[k].bbox == d.bbox && o.detections[k].score == d.score) at = k;
      }
      if (at == o.detections.size()) o.detections.push_back(d);
      unknown.push_back(at);
    }
  }
  // Objects through the object segmenter, the box through the box segmenter (its walls are too
  // thin for a 96 px crop).
  std::vector<Detection> objects, boxes;
  std::vector<size_t> object_at, box_at;
  for (size_t i = 0; i < o.detections.size(); ++i) {
    const bool is_box = o.detections[i].cls == ObjectClass::kBox;
    (is_box ? boxes : objects).push_back(o.detections[i]);
    (is_box ? box_at : object_at).push_back(i);
  }
  std::vector<CropMasks> crops(o.detections.size());
  {
    auto seg = segmenter_->Segment(bgr, objects);
    for (size_t k = 0; k < seg.size(); ++k) crops[object_at[k]] = std::move(seg[k]);
    auto box_seg = box_segmenter_->Segment(bgr, boxes);
    for (size_t k = 0; k < box_seg.size(); ++k) crops[box_at[k]] = std::move(box_seg[k]);
  }
  // The objects of unknown classes segmented without a class plane (a class the segmenter
  // knows would make it look for that class's shape); their detections keep their own masks.
  std::map<size_t, CropMasks> unknown_crops;
  if (!unknown.empty()) {
    std::vector<Detection> u;
    for (size_t i : unknown) {
      u.push_back(o.detections[i]);
      u.back().cls = ObjectClass::kUnknown;
    }
    auto seg = segmenter_->Segment(bgr, u);
    for (size_t k = 0; k < seg.size(); ++k) unknown_crops[unknown[k]] = std::move(seg[k]);
  }
  auto mask_of = [&](const CropMasks& c) {
    const cv::Rect r = c.crop & cv::Rect(0, 0, bgr.cols, bgr.rows);
    return r.area() == 0 ? cv::Mat() : cv::Mat(c.object(r - c.crop.tl()) > 0.5f);
  };
  const cv::Rect full(0, 0, bgr.cols, bgr.rows);
  o.masks.resize(o.detections.size());
  o.mask_rects.resize(o.detections.size());
  for (size_t i = 0; i < crops.size(); ++i) {
    const cv::Rect r = crops[i].crop & full;
    o.mask_rects[i] = r;
    o.masks[i] = cv::Mat::zeros(r.size(), CV_8UC1);
    if (r.area() == 0) continue;
    o.masks[i] = crops[i].object(r - crops[i].crop.tl()) > 0.5f;
    const cv::Rect tight = cv::boundingRect(o.masks[i]);
    if (tight.area() > 0) o.detections[i].bbox = cv::Rect2f(tight + r.tl());
  }
  // Which detections become objects: the known ones, then those of unknown classes.
  bool have_box = false;
  auto keep = [&](size_t i, ObjectClass as) {
    const Detection& d = o.detections[i];
    const cv::Mat mask = as == ObjectClass::kUnknown ? mask_of(unknown_crops.at(i)) : o.masks[i];
    if (mask.empty() || cv::countNonZero(mask) < 30) return;
    if (d.cls == ObjectClass::kBox && have_box) return;
    for (int k : o.kept) {
      if (BoxIou(o.detections[static_cast<size_t>(k)].bbox, d.bbox) > 0.7f) return;
    }
    if (d.cls == ObjectClass::kBox) have_box = true;
    o.kept.push_back(static_cast<int>(i));
    o.kept_cls.push_back(as);
  };
  for (size_t i = 0; i < o.detections.size(); ++i) {
    if (o.detections[i].score >= keep_score) keep(i, o.detections[i].cls);
  }
  for (size_t i : unknown) keep(i, ObjectClass::kUnknown);
  // Paste: each pixel goes to the kept mask with the highest probability above 0.5.
  cv::Mat best(bgr.size(), CV_32FC1, cv::Scalar(0.5f));
  o.instance = cv::Mat::zeros(bgr.size(), CV_16UC1);
  o.class_id = cv::Mat::zeros(bgr.size(), CV_8UC1);
  o.affordance = cv::Mat::zeros(bgr.size(), CV_8UC1);
  for (size_t k = 0; k < o.kept.size(); ++k) {
    const size_t i = static_cast<size_t>(o.kept[k]);
    const CropMasks& c = o.kept_cls[k] == ObjectClass::kUnknown ? unknown_crops.at(i) : crops[i];
    const cv::Rect r = c.crop & full;
    if (r.area() == 0) continue;
    const cv::Point off = r.tl() - c.crop.tl();
    const uint16_t id = static_cast<uint16_t>(k + 1);
    const uchar cls = static_cast<uchar>(o.kept_cls[k]);
    if (o.kept_cls[k] == ObjectClass::kBox) o.box_instance = id;
    for (int y = 0; y < r.height; ++y) {
      const float* p = c.object.ptr<float>(y + off.y) + off.x;
      float* b = best.ptr<float>(y + r.y) + r.x;
      uint16_t* in = o.instance.ptr<uint16_t>(y + r.y) + r.x;
      uchar* cl = o.class_id.ptr<uchar>(y + r.y) + r.x;
      uchar* af = o.affordance.ptr<uchar>(y + r.y) + r.x;
      for (int x = 0; x < r.width; ++x) {
        if (p[x] <= b[x]) continue;
        b[x] = p[x];
        in[x] = id;
        cl[x] = cls;
        uchar bits = 0;
        for (int a = 0; a < 4; ++a) {
          if (c.aff[static_cast<size_t>(a)].at<float>(y + off.y, x + off.x) > 0.5f) bits |= 1 << a;
        }
        af[x] = bits;
      }
    }
  }
  o.compartments = LabelCompartments(o.instance, o.affordance, o.box_instance, &o.part);
  return o;
}

LearnedPerception::LearnedPerception(std::shared_ptr<const LearnedModels> models,
                                     PerceptionOptions options, bool use_depth, bool model_depth)
    : models_(std::move(models)), options_(std::move(options)), use_depth_(use_depth) {
  // RGB alone: depth from the dictionary's models fitted to the masks (model_depth.h), or flat
  // layers (the paper's way) without a dictionary or as `learned-flat`.
  model_depth_ = !use_depth_ && model_depth && options_.dictionary != nullptr;
  name_ = use_depth_ ? "learned-rgbd" : model_depth ? "learned" : "learned-flat";
  if (!use_depth_ && !model_depth_) options_.perspective = false;
  oracle_amodal_ = options_.completion && !options_.completer;
  options_.mask_margin_px = 3;
}

LabelMaps LearnedPerception::Labels(const cv::Mat& bgr, const cv::Mat& depth,
                                    LearnedOutput* out) const {
  LearnedOutput o = models_->Run(bgr);
  LabelMaps maps;
  maps.instance = o.instance;
  maps.class_id = o.class_id;
  maps.affordance = o.affordance;
  maps.part = o.part;
  if (use_depth_) maps.depth = depth;
  maps.identity.box = "box";
  for (int k = 1; k <= o.compartments; ++k)
    maps.identity.compartments[k] = "box/compartment_" + std::to_string(k);
  // Names: the dictionary's asset of that class when it is the only one, else the asset whose
  // mean colour is nearest when clearly so (a yellow vs a blue cup), else "<class>_<id>".
  std::set<std::string> used;
  std::vector<std::pair<double, int>> by_confidence;
  for (size_t k = 0; k < o.kept.size(); ++k)
    by_confidence.emplace_back(-o.detections[static_cast<size_t>(o.kept[k])].score,
                               static_cast<int>(k));
  std::sort(by_confidence.begin(), by_confidence.end());
  for (const auto& [neg_score, k] : by_confidence) {
    const Detection& d = o.detections[static_cast<size_t>(o.kept[static_cast<size_t>(k)])];
    const ObjectClass cls = o.kept_cls[static_cast<size_t>(k)];
    const int id = k + 1;
    if (!use_depth_ || depth.empty()) maps.vertical[id] = d.vertical();
    if (cls == ObjectClass::kBox) continue;
    std::string name = std::string(ClassName(cls)) + "_" + std::to_string(id);
    if (options_.dictionary && cls != ObjectClass::kUnknown) {
      std::map<std::string, cv::Scalar> candidates;
      for (const PoseEntry* e : options_.dictionary->Entries()) {
        if (e->cls != cls || candidates.count(e->name)) continue;
        candidates[e->name] = cv::mean(e->appearance.rgb, e->appearance.mask);
      }
      const cv::Mat mine = o.instance == id;
      const cv::Scalar m = cv::mean(bgr, mine);
      std::vector<std::pair<double, std::string>> dist;
      for (const auto& [n, c] : candidates) dist.emplace_back(cv::norm(m - c), n);
      std::sort(dist.begin(), dist.end());
      if (dist.size() == 1 || (dist.size() > 1 && dist[0].first < 0.6 * dist[1].first)) {
        if (!used.count(dist[0].second)) name = dist[0].second;
      }
    }
    used.insert(name);
    maps.identity.objects[id] = name;
  }
  if (out) *out = std::move(o);
  return maps;
}

ParsedScene LearnedPerception::Parse(const Observation& observation) const {
  const View& view = observation.view;
  LearnedOutput out;
  LabelMaps maps = Labels(view.rgb, observation.has(kChannelDepth) ? view.depth : cv::Mat(), &out);
  BoxBackground under;
  if (options_.box_layout && out.box_instance) {
    const BoxLayout layout = FitBoxLayout(maps, out.box_instance, view.camera);
    if (ApplyBoxLayout(layout, out.box_instance, view.camera, use_depth_ || model_depth_, &maps,
                       &under) >= 0) {
      maps.box_under = &under;
    }
  }
  if (model_depth_)
    maps.depth =
        DepthFromModels(maps, view.camera, *options_.dictionary, &maps.axis, at::get_num_threads());
  // `--completion oracle`: the renderer's amodal masks, each given to the learned instance it
  // covers most of (at least half of the instance's pixels).
  std::map<int, cv::Mat> amodal;
  if (oracle_amodal_ && observation.has(kChannelAmodal)) {
    std::map<int, std::pair<double, int>> best;  // learned id → (fraction, renderer id)
    for (const auto& [rid, mask] : view.amodal) {
      if (mask.size() != maps.instance.size()) continue;
      std::map<int, int> hits;
      for (int y = 0; y < mask.rows; ++y) {
        const uchar* m = mask.ptr<uchar>(y);
        const uint16_t* in = maps.instance.ptr<uint16_t>(y);
        for (int x = 0; x < mask.cols; ++x) {
          if (in[x] && m[x]) ++hits[in[x]];
        }
      }
      for (const auto& [id, h] : hits) {
        const double f =
            static_cast<double>(h) / std::max(1, cv::countNonZero(maps.instance == id));
        auto& b = best[id];
        if (f >= 0.5 && f > b.first) b = {f, rid};
      }
    }
    for (const auto& [id, b] : best) {
      if (b.second) amodal[id] = view.amodal.at(b.second);
    }
    maps.amodal = &amodal;
  }
  return BuildParsedScene(view.rgb, view.camera, maps, options_);
}

}  // namespace simip::planner::learned
