#pragma once

// The planner's door to the learned parts: everything that needs libtorch is made behind it,
// in the torch plugin (core/plugin.h), loaded the first time a network is asked for. This header
// and plugin.cc are torch-free; plugin_entry.cc (in the plugin) fills the table.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "planner/perception.h"

namespace simip::planner::learned {

class IpmCorrector;

/// What the plugin gives the planner and the loop. One table, filled by plugin_entry.cc.
struct PlannerPlugin {
  /// The learned perception `name` (learned, learned-rgbd, learned-flat) on the networks of
  /// `perception_dir`; with `learned_completion` its completer is PCNet-M + PCNet-C from
  /// `models_dir`. Throws InputError for missing or bad weights.
  std::unique_ptr<Perception> (*make_perception)(const std::string& name, PerceptionOptions options,
                                                 const std::string& perception_dir,
                                                 const std::string& models_dir,
                                                 bool learned_completion);
  /// The learned completer alone (for the oracle perception with `--completion learned`).
  std::shared_ptr<const Completer> (*make_completer)(const std::string& models_dir);
  /// The IPM correction network of `weights`, and its use on the four warped side views and
  /// their blend.
  std::shared_ptr<const IpmCorrector> (*make_ipm_corrector)(const std::string& weights,
                                                            int threads);
  cv::Mat (*correct_ipm)(const IpmCorrector& corrector, const std::vector<cv::Mat>& warped,
                         const cv::Mat& blend);
};

/// The table, loading the plugin on first use (throws InputError when it cannot be loaded).
/// A program that links the plugin's code itself (the tests and benchmarks of the networks)
/// gets its own copy without loading anything.
const PlannerPlugin& Plugin();

}  // namespace simip::planner::learned

extern "C" {
/// The plugin's entry point (plugin_entry.cc).
const simip::planner::learned::PlannerPlugin* simip_torch_planner_plugin();
}
