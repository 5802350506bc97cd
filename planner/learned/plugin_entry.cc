// The planner's table of the torch plugin (plugin.h): the only symbols the rest of simip looks
// up in it.
#include "planner/learned/completion.h"
#include "planner/learned/ipm_correction.h"
#include "planner/learned/learned_perception.h"
#include "planner/learned/plugin.h"

namespace simip::planner::learned {
namespace {

std::unique_ptr<Perception> MakeLearnedPerception(const std::string& name,
                                                  PerceptionOptions options,
                                                  const std::string& perception_dir,
                                                  const std::string& models_dir,
                                                  bool learned_completion) {
  // The perception's weights first: their errors name the detector, the first file needed.
  auto models = std::make_shared<const LearnedModels>(perception_dir, 1, options.unknown_objects);
  if (learned_completion) options.completer = std::make_shared<LearnedCompleter>(models_dir);
  return std::make_unique<LearnedPerception>(models, options, name == "learned-rgbd",
                                             name != "learned-flat");
}

std::shared_ptr<const Completer> MakeCompleter(const std::string& models_dir) {
  return std::make_shared<const LearnedCompleter>(models_dir);
}

std::shared_ptr<const IpmCorrector> MakeIpmCorrector(const std::string& weights, int threads) {
  return std::make_shared<const IpmCorrector>(weights, threads);
}

cv::Mat CorrectIpm(const IpmCorrector& corrector, const std::vector<cv::Mat>& warped,
                   const cv::Mat& blend) {
  return corrector.Correct(warped, blend);
}

constexpr PlannerPlugin kTable{MakeLearnedPerception, MakeCompleter, MakeIpmCorrector, CorrectIpm};

}  // namespace
}  // namespace simip::planner::learned

extern "C" const simip::planner::learned::PlannerPlugin* simip_torch_planner_plugin() {
  return &simip::planner::learned::kTable;
}
