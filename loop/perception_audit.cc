#include "loop/perception_audit.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "loop/metrics.h"
#include "planner/learned/coco_eval.h"

namespace simip::loop {

PerceptionAudit AuditPerception(const planner::ParsedScene& parsed, const View& truth,
                                const SceneLabels& labels) {
  PerceptionAudit a;
  const cv::Mat inst = parsed.ComposeInstance();
  struct Obj {
    const ObjectLabel* label;
    cv::Mat mask;
  };
  std::vector<Obj> objs;
  for (const ObjectLabel& o : labels.objects) {
    if (o.cls == ObjectClass::kBox) continue;
    cv::Mat m = truth.instance == o.id;
    if (cv::countNonZero(m) == 0) continue;
    objs.push_back({&o, m});
  }
  struct Lay {
    const planner::Layer* layer;
    cv::Mat mask;
  };
  std::vector<Lay> lays;
  for (const planner::Layer& l : parsed.layers) {
    cv::Mat m = inst == l.id;
    if (cv::countNonZero(m) > 0) lays.push_back({&l, m});
  }
  a.objects = static_cast<int>(objs.size());
  // Greedy one-to-one matching by mask IoU, best pairs first.
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < objs.size(); ++i) {
    for (size_t j = 0; j < lays.size(); ++j) {
      const double iou = MaskIou(objs[i].mask, lays[j].mask);
      if (iou > 0) pairs.emplace_back(iou, i, j);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& x, const auto& y) {
    return std::get<0>(x) != std::get<0>(y) ? std::get<0>(x) > std::get<0>(y)
                                            : std::make_pair(std::get<1>(x), std::get<2>(x)) <
                                                  std::make_pair(std::get<1>(y), std::get<2>(y));
  });
  std::vector<int> obj_match(objs.size(), -1), lay_match(lays.size(), -1);
  std::vector<double> obj_iou(objs.size(), 0.0);
  for (const auto& [iou, i, j] : pairs) {
    if (iou < 0.5 || obj_match[i] >= 0 || lay_match[j] >= 0) continue;
    obj_match[i] = static_cast<int>(j);
    lay_match[j] = static_cast<int>(i);
    obj_iou[i] = iou;
  }
  double sum = 0;
  for (size_t i = 0; i < objs.size(); ++i) {
    const ObjectLabel& o = *objs[i].label;
    sum += obj_iou[i];
    if (obj_match[i] < 0) {
      a.missed.push_back(o.name);
      continue;
    }
    const planner::Layer& l = *lays[static_cast<size_t>(obj_match[i])].layer;
    if (l.cls != o.cls) a.wrong_class.push_back(o.name);
    if (l.vertical != o.vertical) a.wrong_pose.push_back(o.name);
    if (obj_iou[i] < 0.8) a.low_iou.push_back(o.name);
  }
  for (size_t j = 0; j < lays.size(); ++j) {
    if (lay_match[j] < 0) a.ghosts.push_back(lays[j].layer->name);
  }
  a.instance_miou = objs.empty() ? 1.0 : sum / static_cast<double>(objs.size());

  // Affordance: the parse's composited map against the rendered one, per bit.
  double aff_sum = 0;
  int bits = 0;
  if (!parsed.affordance.empty() && parsed.affordance.size() == truth.affordance.size()) {
    for (const uchar bit : {kGrasp, kPlaceOn, kObstruct, kHole}) {
      const cv::Mat p = (parsed.affordance & bit) != 0, t = (truth.affordance & bit) != 0;
      if (cv::countNonZero(p | t) == 0) continue;
      aff_sum += MaskIou(p, t);
      ++bits;
    }
  }
  a.affordance_miou = bits ? aff_sum / bits : 1.0;

  // Detection: the layers' boxes as detections (score 1) against the visible objects' boxes.
  namespace L = planner::learned;
  std::vector<L::CocoBox> gt, dt;
  for (const Obj& o : objs) {
    const cv::Rect r = cv::boundingRect(o.mask);
    gt.push_back({1, static_cast<int>(o.label->cls), static_cast<double>(r.x),
                  static_cast<double>(r.y), static_cast<double>(r.width),
                  static_cast<double>(r.height), 1.0});
  }
  for (const Lay& l : lays) {
    const cv::Rect r = cv::boundingRect(l.mask);
    dt.push_back({1, static_cast<int>(l.layer->cls), static_cast<double>(r.x),
                  static_cast<double>(r.y), static_cast<double>(r.width),
                  static_cast<double>(r.height), 1.0});
  }
  a.detection_map = gt.empty() ? 1.0 : L::EvaluateDetections(gt, dt).map;
  return a;
}

Json AuditToJson(const PerceptionAudit& a) {
  return {{"detection_map", a.detection_map},
          {"instance_miou", a.instance_miou},
          {"affordance_miou", a.affordance_miou},
          {"objects", a.objects},
          {"missed", a.missed},
          {"ghosts", a.ghosts},
          {"wrong_class", a.wrong_class},
          {"wrong_pose", a.wrong_pose},
          {"low_iou", a.low_iou},
          {"differs", a.differs()}};
}

}  // namespace simip::loop
