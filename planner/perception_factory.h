#pragma once

#include <memory>
#include <string>

#include "planner/perception.h"

namespace simip::planner {

/// The perception called `name`: "oracle", "learned" (RGB only) or "learned-rgbd" (RGB and
/// depth), the learned ones with the weights in `models_dir` (detector.pt, segmenter.pt).
/// Throws InputError for an unknown name, a build without libtorch, or missing or bad weights.
std::unique_ptr<Perception> MakePerception(const std::string& name,
                                           const PerceptionOptions& options,
                                           const std::string& models_dir);

}  // namespace simip::planner
