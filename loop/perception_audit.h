#pragma once

#include <string>
#include <vector>

#include "core/io.h"
#include "core/labels.h"
#include "core/view.h"
#include "planner/scene.h"

namespace simip::loop {

/// How a perception's parse of the initial scene compares with the renderer's labels (the
/// judge's side of the wall; the planner never sees this). The paper's Table V figures per run,
/// and what a `perception` failure is.
struct PerceptionAudit {
  double detection_map = 0;         ///< COCO AP@[.50:.95] of the layers' boxes on this scene
  double instance_miou = 0;         ///< mean over visible objects of the matched layer's mask IoU
  double affordance_miou = 0;       ///< mean over the four bits of the composited map's IoU
  int objects = 0;                  ///< visible objects (not the box)
  std::vector<std::string> missed;  ///< objects no layer overlaps with IoU ≥ 0.5
  std::vector<std::string> ghosts;  ///< layers that match no object
  std::vector<std::string> wrong_class;  ///< matched, other class
  std::vector<std::string> wrong_pose;   ///< matched, lying/standing differs
  std::vector<std::string> low_iou;      ///< matched with mask IoU < 0.8
  /// Any of the five lists non-empty: the parse differs from the truth.
  bool differs() const {
    return !missed.empty() || !ghosts.empty() || !wrong_class.empty() || !wrong_pose.empty() ||
           !low_iou.empty();
  }
};

/// Compares `parsed` (a perception's layers) with the top view's labels `truth` and `labels`.
PerceptionAudit AuditPerception(const planner::ParsedScene& parsed, const View& truth,
                                const SceneLabels& labels);

Json AuditToJson(const PerceptionAudit& a);

}  // namespace simip::loop
