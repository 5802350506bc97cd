#include "planner/perception_factory.h"

#include <filesystem>

#include "core/errors.h"
#ifdef SIMIP_HAVE_TORCH
#include "planner/learned/completion.h"
#include "planner/learned/learned_perception.h"
#endif

namespace simip::planner {

void CheckCompletion(const std::string& completion) {
  if (completion != "on" && completion != "learned" && completion != "oracle" &&
      completion != "off") {
    throw InputError("--completion", 0, "",
                     "expected learned, oracle, off or on, got '" + completion + "'");
  }
}

std::string PerceptionModelsDir(const std::string& models_dir, const std::string& view) {
  return view == "ipm-corrected" ? models_dir + "/ipm" : models_dir;
}

std::unique_ptr<Perception> MakePerception(const std::string& name, PerceptionOptions options,
                                           const std::string& models_dir,
                                           const std::string& completion, const std::string& view) {
  CheckCompletion(completion);
  const bool learned = name == "learned" || name == "learned-rgbd" || name == "learned-flat";
  if (name != "oracle" && !learned) {
    throw InputError(
        "--perception", 0, "",
        "unknown perception '" + name + "' (oracle, learned, learned-rgbd, learned-flat)");
  }
  if (completion == "off") options.completion = false;
  const bool learned_completion =
      options.completion && (completion == "learned" || (completion == "on" && learned));
#ifdef SIMIP_HAVE_TORCH
  // The perception's weights first: their errors name the detector, the first file needed.
  std::shared_ptr<const learned::LearnedModels> models;
  if (learned) {
    const std::string dir = PerceptionModelsDir(models_dir, view);
    if (dir != models_dir && !std::filesystem::is_directory(dir)) {
      throw InputError(dir, 0, "",
                       "the networks for --view " + view +
                           " are missing (train them with `simip train detector|segmenter|"
                           "box-segmenter --view " +
                           view + "`; models/README.md)");
    }
    models = std::make_shared<const learned::LearnedModels>(dir, 1, options.unknown_objects);
  }
  if (learned_completion)
    options.completer = std::make_shared<learned::LearnedCompleter>(models_dir);
  if (!learned) return std::make_unique<OraclePerception>(options);
  return std::make_unique<learned::LearnedPerception>(models, options, name == "learned-rgbd",
                                                      name != "learned-flat");
#else
  (void)models_dir;
  if (learned || learned_completion) {
    throw InputError(learned ? "--perception" : "--completion", 0, "",
                     "'" + (learned ? name : completion) +
                         "' needs libtorch: this build has SIMIP_WITH_TORCH=OFF");
  }
  return std::make_unique<OraclePerception>(options);
#endif
}

}  // namespace simip::planner
