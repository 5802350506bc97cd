#pragma once

#include <memory>
#include <string>

#include "planner/perception.h"

namespace simip::planner {

/// The perception called `name`: "oracle", "learned" (RGB only) or "learned-rgbd" (RGB and
/// depth), the learned ones with the weights in `models_dir` (detector.pt, segmenter.pt).
/// `completion`: "learned" (PCNet-M + PCNet-C, completion_*.pt in `models_dir`), "oracle" (the
/// renderer's amodal masks and the pose dictionary), "off", or "on" — learned for the learned
/// perceptions, oracle for the oracle. `options.completion` false means off whatever it says.
/// `view` is what the perception will see (`--view`): on `ipm-corrected` views the learned
/// perception's networks are those trained on corrected views (PerceptionModelsDir).
/// Throws InputError for an unknown name, a build without libtorch, or missing or bad weights.
std::unique_ptr<Perception> MakePerception(const std::string& name, PerceptionOptions options,
                                           const std::string& models_dir,
                                           const std::string& completion = "on",
                                           const std::string& view = "top");

/// Where the detector and segmenters for `view` are: `models_dir`, or its `ipm/` folder for
/// `ipm-corrected` (networks trained on corrected IPM views: `simip train … --view
/// ipm-corrected`). The completion and IPM correction networks are always in `models_dir`.
std::string PerceptionModelsDir(const std::string& models_dir, const std::string& view);

/// Throws InputError (`--completion`) unless `completion` is on, learned, oracle or off.
void CheckCompletion(const std::string& completion);

}  // namespace simip::planner
