// simip eval completion: the learned de-occlusion against the exact truth of `simip generate
// --occluder-free` (amodal masks and the top view without the objects in front).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "app/commands.h"
#include "app/learned/plugin.h"
#include "core/errors.h"
#include "core/io.h"
#include "planner/learned/completion.h"
#include "planner/learned/dataset.h"
#include "planner/learned/detector.h"

namespace simip::app::learned {
namespace {

struct Mean {
  double sum = 0, sq = 0;
  int64_t n = 0;
  void Add(double x) {
    sum += x;
    sq += x * x;
    ++n;
  }
  Json ToJson() const {
    const double m = n ? sum / static_cast<double>(n) : 0.0;
    const double var =
        n > 1 ? (sq - static_cast<double>(n) * m * m) / static_cast<double>(n - 1) : 0.0;
    return {{"mean", m}, {"sd", std::sqrt(std::max(0.0, var))}, {"n", n}};
  }
};

// Mean absolute and squared error per channel value (in [0, 1]) of a and b over `mask`.
std::pair<double, double> Errors(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  double l1 = 0, l2 = 0;
  int64_t n = 0;
  for (int y = 0; y < a.rows; ++y) {
    const cv::Vec3b* pa = a.ptr<cv::Vec3b>(y);
    const cv::Vec3b* pb = b.ptr<cv::Vec3b>(y);
    const uchar* m = mask.ptr<uchar>(y);
    for (int x = 0; x < a.cols; ++x) {
      if (!m[x]) continue;
      for (int c = 0; c < 3; ++c) {
        const double d = (pa[x][c] - pb[x][c]) / 255.0;
        l1 += std::abs(d);
        l2 += d * d;
      }
      n += 3;
    }
  }
  return n ? std::pair{l1 / static_cast<double>(n), l2 / static_cast<double>(n)}
           : std::pair{0.0, 0.0};
}

double Iou(const cv::Mat& a, const cv::Mat& b) {
  const double inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? inter / uni : 1.0;
}

}  // namespace

int EvalCompletion(const EvalArgs& args) {
  namespace L = planner::learned;
  using Clock = std::chrono::steady_clock;
  const std::string models_dir = args.models.empty() ? DefaultModelsDir() : args.models;
  const auto images = L::LoadDataset(args.data, args.split);
  L::SetTorchThreads(args.threads);
  const L::LearnedCompleter completer(models_dir);
  // Methods: the layer without completion (hidden pixels black), OpenCV inpainting from the
  // visible object (the planner's fallback), PCNet-C. Content uses the true hole so that it
  // measures PCNet-C alone; the masks are PCNet-M's with PCNet's order recovery.
  const char* names[3] = {"none", "inpaint", "learned"};
  Mean hole_l1[3], hole_l2[3], crop_l1[3], crop_l2[3], iou_hidden[2], iou_amodal[2];
  // The resolution floor: the truth itself through PCNet-C's crop and back.
  Mean floor_l1, floor_l2;
  // Pixels the box's walls hide are not scored: the box is background to the completion (never
  // an occluder) and the occluder-free render keeps it, so the truth there is the wall.
  int64_t box_hidden_px = 0;
  int box_hidden_objects = 0;
  Mean mask_ms, content_ms;
  int objects = 0, images_used = 0, examples = 0;
  const std::string ex_dir = args.common.out + "/examples";
  std::filesystem::create_directories(ex_dir);
  for (const auto& im : images) {
    bool any = false;
    for (const auto& o : im.objects) any = any || !o.amodal.empty();
    if (!any) continue;
    const cv::Mat bgr = L::ReadImage(im.rgb, CV_8UC3);
    const cv::Mat inst = L::ReadImage(im.instance, CV_16UC1);
    int box_id = 0;
    for (const auto& o : im.objects)
      if (o.cls == ObjectClass::kBox) box_id = o.object_id;
    auto t0 = Clock::now();
    const std::map<int, cv::Mat> amodal = completer.Amodal(bgr, inst, box_id);
    const double amodal_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    int occluded_here = 0;
    for (const auto& o : im.objects) {
      if (o.amodal.empty() || o.cls == ObjectClass::kBox) continue;
      const cv::Mat truth_amodal = L::ReadImage(o.amodal, CV_8UC1) != 0;
      const cv::Mat free = L::ReadImage(o.occluder_free, CV_8UC3);
      const cv::Mat visible = inst == o.object_id;
      const cv::Mat by_box = truth_amodal & ~visible & (inst == box_id);
      const cv::Mat hidden = truth_amodal & ~visible & ~by_box;
      if (box_id && cv::countNonZero(by_box) > 0) {
        ++box_hidden_objects;
        box_hidden_px += cv::countNonZero(by_box);
      }
      if (cv::countNonZero(hidden) < 20 || cv::countNonZero(visible) < 20) continue;
      ++objects;
      ++occluded_here;
      // Masks.
      const auto it = amodal.find(o.object_id);
      const cv::Mat pred = it != amodal.end() ? it->second : visible;
      iou_hidden[0].Add(Iou(cv::Mat::zeros(hidden.size(), CV_8UC1), hidden));
      iou_hidden[1].Add(Iou(pred & ~visible, hidden));
      iou_amodal[0].Add(Iou(visible, truth_amodal));
      iou_amodal[1].Add(Iou(pred, truth_amodal));
      // Content on the true hole.
      cv::Mat filled[3];
      filled[0] = bgr.clone();
      filled[0].setTo(cv::Scalar::all(0), hidden);
      {
        cv::Mat in;
        cv::inpaint(bgr, ~visible, in, 3.0, cv::INPAINT_NS);
        filled[1] = bgr.clone();
        in.copyTo(filled[1], hidden);
      }
      t0 = Clock::now();
      filled[2] = completer.CompleteContent(bgr, visible, hidden);
      content_ms.Add(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      {
        const cv::Rect c = L::CompletionCrop(cv::boundingRect(visible | hidden));
        const cv::Rect img(0, 0, bgr.cols, bgr.rows), inter = c & img;
        cv::Mat canvas = cv::Mat::zeros(c.size(), CV_8UC3), small, up, through = bgr.clone();
        free(inter).copyTo(canvas(inter - c.tl()));
        cv::resize(canvas, small, {completer.content_crop(), completer.content_crop()}, 0, 0,
                   cv::INTER_AREA);
        cv::resize(small, up, c.size(), 0, 0, cv::INTER_LINEAR);
        up(inter - c.tl()).copyTo(through(inter), hidden(inter));
        const auto [f1, f2] = Errors(through, free, hidden);
        floor_l1.Add(f1);
        floor_l2.Add(f2);
      }
      const cv::Rect crop =
          L::CompletionCrop(cv::boundingRect(truth_amodal)) & cv::Rect(0, 0, bgr.cols, bgr.rows);
      cv::Mat truth_obj = cv::Mat::zeros(bgr.size(), CV_8UC3);
      free.copyTo(truth_obj, truth_amodal);
      for (int k = 0; k < 3; ++k) {
        const auto [h1, h2] = Errors(filled[k], free, hidden);
        hole_l1[k].Add(h1);
        hole_l2[k].Add(h2);
        cv::Mat obj = cv::Mat::zeros(bgr.size(), CV_8UC3);
        filled[k].copyTo(obj, truth_amodal);
        const cv::Mat all = cv::Mat::ones(crop.size(), CV_8UC1);
        const auto [c1, c2] = Errors(obj(crop), truth_obj(crop), all);
        crop_l1[k].Add(c1);
        crop_l2[k].Add(c2);
      }
      if (examples < 12) {
        // Input (hidden pixels black) | inpainted | learned | truth, and the masks below.
        const cv::Size s(128, 128);
        std::vector<cv::Mat> row;
        for (const cv::Mat& m : {filled[0], filled[1], filled[2], free}) {
          cv::Mat r;
          cv::resize(m(crop), r, s, 0, 0, cv::INTER_AREA);
          row.push_back(r);
        }
        std::vector<cv::Mat> masks;
        for (const cv::Mat& m : {visible, cv::Mat(pred & ~visible), hidden, truth_amodal}) {
          cv::Mat r, c;
          cv::resize(m(crop), r, s, 0, 0, cv::INTER_NEAREST);
          cv::cvtColor(r, c, cv::COLOR_GRAY2BGR);
          masks.push_back(c);
        }
        cv::Mat top, bottom, sheet;
        cv::hconcat(row, top);
        cv::hconcat(masks, bottom);
        cv::vconcat(top, bottom, sheet);
        WritePngAtomic(ex_dir + "/" + std::to_string(examples) + ".png", sheet);
        ++examples;
      }
    }
    if (occluded_here > 0) {
      ++images_used;
      mask_ms.Add(amodal_ms / occluded_here);
    }
    if (!args.common.quiet && images_used % 20 == 1 && occluded_here > 0)
      std::printf("%d occluded objects in %d images\n", objects, images_used);
  }
  if (objects == 0) {
    // A dataset made with --occluder-free may just have no occlusion in this split: then the
    // metrics are empty; without the flag there is no truth to score against.
    bool occluder_free = false;
    try {
      occluder_free =
          Json::parse(ReadFile(args.data + "/generate.json")).value("occluder_free", false);
    } catch (const std::exception&) {
    }
    if (!occluder_free) {
      throw InputError(args.data + "/annotations.json", 0, "",
                       "no completion truth in split '" + args.split +
                           "' (make the dataset with simip generate --occluder-free)");
    }
    if (!args.common.quiet)
      std::printf("no object in split '%s' is hidden by another\n", args.split.c_str());
  }
  Json m;
  m["data"] = args.data;
  m["split"] = args.split;
  m["models"] = models_dir;
  m["objects"] = objects;
  m["images"] = images_used;
  m["note"] =
      "errors per channel value in [0,1]; hole = the pixels other objects hide (true amodal "
      "minus visible minus what the box hides: the box stays in the occluder-free render), "
      "objects with >= 20 such pixels; content completed on the true hole; crop = the object alone "
      "(zero "
      "outside its true amodal mask) in its completion crop; masks from PCNet-M with order "
      "recovery";
  for (int k = 0; k < 3; ++k) {
    m["content"][names[k]] = {{"hole_l1", hole_l1[k].ToJson()},
                              {"hole_l2", hole_l2[k].ToJson()},
                              {"crop_l1", crop_l1[k].ToJson()},
                              {"crop_l2", crop_l2[k].ToJson()}};
  }
  m["content_resolution_floor"] = {
      {"note", "the occluder-free truth through PCNet-C's crop (" +
                   std::to_string(completer.content_crop()) + " px, as CompleteContent) and back"},
      {"hole_l1", floor_l1.ToJson()},
      {"hole_l2", floor_l2.ToJson()}};
  m["mask"]["none"] = {{"hidden_iou", iou_hidden[0].ToJson()},
                       {"amodal_iou", iou_amodal[0].ToJson()}};
  m["mask"]["learned"] = {{"hidden_iou", iou_hidden[1].ToJson()},
                          {"amodal_iou", iou_amodal[1].ToJson()}};
  m["not_scored_hidden_by_box"] = {{"objects", box_hidden_objects}, {"pixels", box_hidden_px}};
  m["timing_ms"] = {{"mask_per_occluded_object", mask_ms.ToJson()},
                    {"content_per_object", content_ms.ToJson()}};
  m["threads"] = args.threads;
  WriteJsonAtomic(args.common.out + "/completion_metrics.json", m);
  if (!args.common.quiet) {
    std::printf("%d occluded objects in %d images\n", objects, images_used);
    for (int k = 0; k < 3; ++k) {
      std::printf(
          "  %-8s hole L1 %.4f L2 %.4f | crop L1 %.4f L2 %.4f\n", names[k],
          hole_l1[k].ToJson()["mean"].get<double>(), hole_l2[k].ToJson()["mean"].get<double>(),
          crop_l1[k].ToJson()["mean"].get<double>(), crop_l2[k].ToJson()["mean"].get<double>());
    }
    std::printf("  (the truth through a %d px crop and back: hole L1 %.4f L2 %.4f)\n",
                completer.content_crop(), floor_l1.ToJson()["mean"].get<double>(),
                floor_l2.ToJson()["mean"].get<double>());
    std::printf(
        "  hidden-part mask IoU: none %.3f, learned %.3f; amodal IoU %.3f → %.3f\n",
        iou_hidden[0].ToJson()["mean"].get<double>(), iou_hidden[1].ToJson()["mean"].get<double>(),
        iou_amodal[0].ToJson()["mean"].get<double>(), iou_amodal[1].ToJson()["mean"].get<double>());
    std::printf("  not scored: %lld px the box's walls hide of %d objects\n",
                static_cast<long long>(box_hidden_px), box_hidden_objects);
    std::printf("metrics in %s/completion_metrics.json, examples in %s\n", args.common.out.c_str(),
                ex_dir.c_str());
  }
  return 0;
}

}  // namespace simip::app::learned
