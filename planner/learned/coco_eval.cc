#include "planner/learned/coco_eval.h"

#include <algorithm>
#include <set>
#include <utility>

namespace simip::planner::learned {

double BoxIou(const CocoBox& a, const CocoBox& b) {
  const double iw = std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x);
  const double ih = std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y);
  if (iw <= 0 || ih <= 0) return 0.0;
  const double inter = iw * ih;
  const double uni = a.w * a.h + b.w * b.h - inter;
  return uni > 0 ? inter / uni : 0.0;
}

namespace {

constexpr int kThresholds = 10;
constexpr int kRecallPoints = 101;

double Threshold(int t) { return 0.5 + 0.05 * t; }

// AP of one category at one threshold from its scored detections (score, is-TP) and the
// number of ground-truth objects.
double AveragePrecision(std::vector<std::pair<double, bool>> scored, int num_gt) {
  // pycocotools sorts with a stable mergesort on −score.
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> recall, precision;
  double tp = 0, fp = 0;
  for (const auto& [score, is_tp] : scored) {
    (is_tp ? tp : fp) += 1;
    recall.push_back(tp / num_gt);
    precision.push_back(tp / (tp + fp));
  }
  for (size_t i = precision.size(); i-- > 1;) {
    precision[i - 1] = std::max(precision[i - 1], precision[i]);
  }
  double sum = 0;
  for (int r = 0; r < kRecallPoints; ++r) {
    const double rt = r / 100.0;
    // searchsorted(recall, rt, side='left')
    const size_t i =
        static_cast<size_t>(std::lower_bound(recall.begin(), recall.end(), rt) - recall.begin());
    if (i < precision.size()) sum += precision[i];
  }
  return sum / kRecallPoints;
}

}  // namespace

CocoEval EvaluateDetections(const std::vector<CocoBox>& ground_truth,
                            const std::vector<CocoBox>& detections, int max_dets) {
  using Key = std::pair<int, int>;  // image, category
  std::map<Key, std::vector<const CocoBox*>> gts, dts;
  std::set<int> categories;
  for (const auto& g : ground_truth) {
    gts[{g.image_id, g.category_id}].push_back(&g);
    categories.insert(g.category_id);
  }
  for (const auto& d : detections) dts[{d.image_id, d.category_id}].push_back(&d);
  // Per category and threshold: (score, TP) of every kept detection.
  std::map<int, std::vector<std::vector<std::pair<double, bool>>>> scored;
  std::map<int, int> num_gt;
  for (int c : categories) scored[c].resize(kThresholds);
  for (const auto& [key, g] : gts) num_gt[key.second] += static_cast<int>(g.size());
  for (auto& [key, d] : dts) {
    if (!categories.count(key.second)) continue;
    std::stable_sort(d.begin(), d.end(),
                     [](const CocoBox* a, const CocoBox* b) { return a->score > b->score; });
    if (static_cast<int>(d.size()) > max_dets) d.resize(static_cast<size_t>(max_dets));
    static const std::vector<const CocoBox*> kNone;
    const auto it = gts.find(key);
    const auto& g = it != gts.end() ? it->second : kNone;
    for (int t = 0; t < kThresholds; ++t) {
      std::vector<bool> taken(g.size(), false);
      for (const CocoBox* det : d) {
        double best = std::min(Threshold(t), 1 - 1e-10);
        int match = -1;
        for (size_t j = 0; j < g.size(); ++j) {
          if (taken[j]) continue;
          const double iou = BoxIou(*det, *g[j]);
          if (iou < best) continue;
          best = iou;
          match = static_cast<int>(j);
        }
        if (match >= 0) taken[static_cast<size_t>(match)] = true;
        scored[key.second][static_cast<size_t>(t)].emplace_back(det->score, match >= 0);
      }
    }
  }
  CocoEval r;
  for (int c : categories) {
    double sum = 0;
    for (int t = 0; t < kThresholds; ++t) {
      const double ap = AveragePrecision(scored[c][static_cast<size_t>(t)], num_gt[c]);
      sum += ap;
      if (t == 0) r.ap50_per_category[c] = ap;
      if (t == 5) r.ap75 += ap;
    }
    r.ap_per_category[c] = sum / kThresholds;
    r.map += r.ap_per_category[c];
    r.ap50 += r.ap50_per_category[c];
  }
  r.categories = static_cast<int>(categories.size());
  if (r.categories > 0) {
    r.map /= r.categories;
    r.ap50 /= r.categories;
    r.ap75 /= r.categories;
  }
  return r;
}

}  // namespace simip::planner::learned
