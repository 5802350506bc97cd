// simip train / eval: the learned perception's networks (planner/learned).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "app/commands.h"
#include "app/learned/plugin.h"
#include "core/errors.h"
#include "core/io.h"
#include "planner/learned/coco_eval.h"
#include "planner/learned/dataset.h"
#include "planner/learned/ipm_correction.h"
#include "planner/learned/learned_perception.h"
#include "planner/learned/train.h"
#include "planner/perception_factory.h"
#include "sim/dataset/coco.h"

namespace simip::app::learned {
namespace {

std::vector<std::string> CommaList(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const auto& a : args) {
    std::stringstream ss(a);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (!item.empty()) out.push_back(item);
    }
  }
  return out;
}

std::string Clock(double s) {
  char b[32];
  const int t = static_cast<int>(s + 0.5);
  std::snprintf(b, sizeof b, "%d:%02d:%02d", t / 3600, t / 60 % 60, t % 60);
  return b;
}

/// Progress with rate and ETA: a rewritten line on a terminal, else a line every 10%.
class RateProgress {
 public:
  RateProgress(std::string what, bool quiet)
      : what_(std::move(what)), quiet_(quiet), tty_(isatty(STDERR_FILENO) != 0) {}
  void Update(int64_t done, int64_t total, const std::string& extra) {
    if (quiet_ || total <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (first_done_ < 0) {
      first_done_ = done - 1;
      start_ = now;
    }
    const double secs = std::chrono::duration<double>(now - start_).count();
    const double rate = secs > 0 ? (done - first_done_) / secs : 0;
    const double eta = rate > 0 ? (total - done) / rate : 0;
    const int decile = static_cast<int>(10 * done / total);
    if (!tty_ && decile == last_decile_ && done != total) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s%s %lld/%lld (%.0f%%) %.2f batches/s ETA %s %s%s", tty_ ? "\r" : "",
                 what_.c_str(), static_cast<long long>(done), static_cast<long long>(total),
                 100.0 * done / total, rate, Clock(eta).c_str(), extra.c_str(),
                 tty_ ? "   " : "\n");
    std::fflush(stderr);
  }
  void Line(const std::string& s) {
    if (quiet_) return;
    std::fprintf(stderr, "%s%s\n", tty_ ? "\r" : "", s.c_str());
  }

 private:
  std::string what_;
  bool quiet_, tty_;
  int64_t first_done_ = -1;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

int TrainNetworks(const TrainArgs& args) {
  planner::learned::TrainOptions o;
  o.kind = args.network;
  o.data_dirs = CommaList(args.data);
  o.split = args.split;
  o.out = args.common.out;
  o.epochs = args.epochs;
  o.lr = args.lr;
  o.hole_l2 = args.hole_l2;
  o.wrong_weight = args.wrong_weight;
  o.crop = args.crop;
  o.seed = args.common.seed;
  o.threads = args.threads;
  o.batch = args.batch;
  o.init = args.init;
  o.view = args.view;
  o.coords = args.coords;
  if (args.view == "ipm-corrected")
    o.ipm_weights = (args.models.empty() ? DefaultModelsDir() : args.models) + "/ipm_correction.pt";
  RateProgress progress("train " + args.network, args.common.quiet);
  o.progress = [&](int64_t done, int64_t total, double loss) {
    char b[48];
    std::snprintf(b, sizeof b, "loss %.4f", loss);
    progress.Update(done, total, b);
  };
  o.log = [&](const std::string& s) { progress.Line(s); };
  const auto r = planner::learned::Train(o);
  if (!args.common.quiet) {
    std::printf(
        "%s: %d epochs (%d resumed) of %lld samples, %.1f s in this run, %d threads, "
        "seed %llu; weights in %s\n",
        args.network.c_str(), r.epochs, r.start_epoch, static_cast<long long>(r.samples), r.seconds,
        args.threads, static_cast<unsigned long long>(args.common.seed), args.common.out.c_str());
    if (!r.classes.empty()) {
      std::string list;
      for (const auto& c : r.classes) list += (list.empty() ? "" : ", ") + c;
      std::printf("classes (in the weights): %s\n", list.c_str());
    }
  }
  return 0;
}

int EvalPerception(const EvalArgs& args) {
  namespace L = planner::learned;
  using Clock = std::chrono::steady_clock;
  if (args.perception != "learned" && args.perception != "learned-rgbd") {
    throw InputError("--perception", 0, "",
                     "expected learned or learned-rgbd, got '" + args.perception + "'");
  }
  const bool rgbd = args.perception == "learned-rgbd";
  if (rgbd && args.view != "top")
    throw InputError("--view", 0, "", "IPM views have no depth: evaluate them with learned");
  const std::string models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  const auto images = L::LoadDataset(args.data, args.split);
  const auto models =
      std::make_shared<const L::LearnedModels>(planner::PerceptionModelsDir(models_dir, args.view),
                                               args.threads, args.unknown_objects == "on");
  std::unique_ptr<const L::IpmCorrector> corrector;
  if (args.view == "ipm-corrected")
    corrector =
        std::make_unique<const L::IpmCorrector>(models_dir + "/ipm_correction.pt", args.threads);
  planner::PoseDictionary dict;
  if (std::filesystem::exists(DefaultPosedictDir() + "/posedict.json"))
    dict = planner::PoseDictionary::Load(DefaultPosedictDir());
  planner::PerceptionOptions popt;
  popt.dictionary = &dict;
  const L::LearnedPerception perception(models, popt, rgbd);

  std::vector<L::CocoBox> gt_boxes, dt_boxes;
  Json detections = Json::array();
  const char* kAffNames[4] = {"grasp", "place_on", "obstruct", "hole"};
  double aff_inter[4] = {}, aff_union[4] = {};
  double iou_sum = 0;
  int objects = 0, found = 0, pose_ok = 0, pose_n = 0, cub_ok = 0, cub_n = 0, unknown_kept = 0;
  std::vector<double> net_ms, parse_ms;
  RateProgress progress("eval", args.common.quiet);
  int done = 0;
  for (const auto& im : images) {
    const cv::Mat rgb = L::ViewImage(im, args.view, corrector.get());
    const cv::Mat gt_inst = L::ReadImage(im.instance, CV_16UC1);
    const cv::Mat gt_aff = L::ReadImage(im.affordance, CV_8UC1);
    cv::Mat depth;
    if (rgbd) {
      cv::Mat d16 = L::ReadImage(im.depth, CV_16UC1);
      d16.convertTo(depth, CV_32FC1, 0.001);
    }
    const auto t0 = Clock::now();
    const L::LearnedOutput out = models->Run(rgb, 0.05f, 0.3f);
    net_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (parse_ms.size() < static_cast<size_t>(args.timed_images)) {
      // Whole perception as the planner runs it: networks at its thresholds + layers.
      View v;
      v.camera = im.camera;
      v.rgb = rgb;
      v.depth = depth;
      const auto t1 = Clock::now();
      (void)perception.Parse(planner::Observe(v, perception.channels()));
      parse_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t1).count());
    }
    for (const auto& o : im.objects) {
      gt_boxes.push_back({im.image_id, static_cast<int>(o.cls), static_cast<double>(o.bbox.x),
                          static_cast<double>(o.bbox.y), static_cast<double>(o.bbox.width),
                          static_cast<double>(o.bbox.height), 1.0});
    }
    for (size_t i = 0; i < out.detections.size(); ++i) {
      const auto& d = out.detections[i];
      L::CocoBox b{im.image_id,  static_cast<int>(d.cls), d.bbox.x, d.bbox.y,
                   d.bbox.width, d.bbox.height,           d.score};
      dt_boxes.push_back(b);
      cv::Mat full = cv::Mat::zeros(rgb.size(), CV_8UC1);
      if (out.mask_rects[i].area() > 0) out.masks[i].copyTo(full(out.mask_rects[i]));
      Json j;
      j["image_id"] = im.image_id;
      j["category_id"] = static_cast<int>(d.cls);
      j["bbox"] = {b.x, b.y, b.w, b.h};
      j["score"] = d.score;
      j["vertical_score"] = d.vertical_prob;
      j["segmentation"] = sim::Rle::FromMask(full).ToJson();
      detections.push_back(j);
    }
    // Instance IoU: each ground-truth object against the predicted instance overlapping it most.
    for (const auto& o : im.objects) {
      const cv::Mat g = gt_inst == o.object_id;
      const int ga = cv::countNonZero(g);
      if (ga == 0) continue;
      std::map<int, int> overlap;
      for (int y = o.bbox.y; y < o.bbox.y + o.bbox.height; ++y) {
        for (int x = o.bbox.x; x < o.bbox.x + o.bbox.width; ++x) {
          if (gt_inst.at<uint16_t>(y, x) == o.object_id && out.instance.at<uint16_t>(y, x))
            ++overlap[out.instance.at<uint16_t>(y, x)];
        }
      }
      double best = 0;
      int best_id = 0;
      for (const auto& [id, n] : overlap) {
        const int pa = cv::countNonZero(out.instance == id);
        const double iou = static_cast<double>(n) / (ga + pa - n);
        if (iou > best) {
          best = iou;
          best_id = id;
        }
      }
      ++objects;
      iou_sum += best;
      if (best >= 0.5) {
        ++found;
        const auto& d =
            out.detections[static_cast<size_t>(out.kept[static_cast<size_t>(best_id - 1)])];
        if (d.cls == o.cls) {
          const bool ok = d.vertical() == o.vertical;
          pose_ok += ok;
          ++pose_n;
          if (o.cls == ObjectClass::kCuboid) {
            cub_ok += ok;
            ++cub_n;
          }
        }
      }
    }
    for (int a = 0; a < 4; ++a) {
      const cv::Mat p = (out.affordance & (1 << a)) != 0, g = (gt_aff & (1 << a)) != 0;
      aff_inter[a] += cv::countNonZero(p & g);
      aff_union[a] += cv::countNonZero(p | g);
    }
    for (ObjectClass c : out.kept_cls) unknown_kept += c == ObjectClass::kUnknown;
    progress.Update(++done, static_cast<int64_t>(images.size()), "");
  }
  const L::CocoEval coco = L::EvaluateDetections(gt_boxes, dt_boxes, 100);
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  Json m;
  m["perception"] = args.perception;
  m["view"] = args.view;
  m["data"] = args.data;
  m["split"] = args.split;
  m["models"] = models_dir;
  m["images"] = images.size();
  m["objects"] = objects;
  Json det;
  det["map"] = coco.map;
  det["ap50"] = coco.ap50;
  det["ap75"] = coco.ap75;
  det["max_dets"] = 100;
  det["detections"] = dt_boxes.size();
  det["definition"] = "COCO bbox AP: IoU .50:.05:.95, 101 recall points, maxDets 100, area all";
  Json per = Json::object();
  for (const auto& [c, ap] : coco.ap_per_category) {
    per[ClassName(static_cast<ObjectClass>(c))] = {{"ap", ap},
                                                   {"ap50", coco.ap50_per_category.at(c)}};
  }
  det["per_category"] = per;
  m["detection"] = det;
  // Objects of classes the weights were not trained with: never counted as another class
  // (their detections are misses or false positives of the classes the weights know).
  {
    const auto& known = models->classes();
    Json unknown = Json::object();
    for (const auto& im : images) {
      for (const auto& o : im.objects) {
        if (std::find(known.begin(), known.end(), o.cls) != known.end()) continue;
        const std::string name = ClassName(o.cls);
        unknown[name] = unknown.value(name, 0) + 1;
      }
    }
    Json names = Json::array();
    for (ObjectClass c : known) names.push_back(ClassName(c));
    m["weights_classes"] = names;
    m["objects_of_classes_unknown_to_the_weights"] = unknown;
    m["objects_reported_unknown"] = unknown_kept;
  }
  m["pose_accuracy"] = pose_n ? static_cast<double>(pose_ok) / pose_n : 0.0;
  m["pose_matched"] = pose_n;
  m["pose_accuracy_cuboid"] = cub_n ? static_cast<double>(cub_ok) / cub_n : 0.0;
  m["pose_matched_cuboid"] = cub_n;
  m["instance_miou"] = objects ? iou_sum / objects : 0.0;
  m["objects_found"] = found;
  Json aff = Json::object();
  double aff_mean = 0;
  for (int a = 0; a < 4; ++a) {
    const double iou = aff_union[a] > 0 ? aff_inter[a] / aff_union[a] : 1.0;
    aff[kAffNames[a]] = iou;
    aff_mean += iou / 4;
  }
  m["affordance_iou"] = aff;
  m["affordance_miou"] = aff_mean;
  m["affordance_definition"] =
      "per channel: IoU of the pixels with that bit, summed over the split";
  m["timing_ms"] = {{"networks_median", median(net_ms)},
                    {"perception_median", median(parse_ms)},
                    {"perception_images", parse_ms.size()},
                    {"threads", args.threads}};
  WriteJsonAtomic(args.common.out + "/metrics.json", m);
  WriteJsonAtomic(args.common.out + "/detections.json", detections);
  if (!args.common.quiet) {
    std::printf(
        "%s on %s (%zu images, %d objects): mAP %.4f, AP50 %.4f, pose %.4f, instance mIoU "
        "%.4f (%d/%d found), affordance mIoU %.4f; perception %.0f ms median (%d threads); "
        "%s/metrics.json\n",
        args.perception.c_str(), args.split.c_str(), images.size(), objects, coco.map, coco.ap50,
        pose_n ? static_cast<double>(pose_ok) / pose_n : 0.0, objects ? iou_sum / objects : 0.0,
        found, objects, aff_mean, median(parse_ms), args.threads, args.common.out.c_str());
  }
  return 0;
}

}  // namespace simip::app::learned
