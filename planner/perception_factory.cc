#include "planner/perception_factory.h"

#include <filesystem>

#include "core/errors.h"
#include "planner/learned/plugin.h"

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
  if (!learned) {
    if (learned_completion) options.completer = learned::Plugin().make_completer(models_dir);
    return std::make_unique<OraclePerception>(options);
  }
  const std::string dir = PerceptionModelsDir(models_dir, view);
  if (dir != models_dir && !std::filesystem::is_directory(dir)) {
    throw InputError(dir, 0, "",
                     "the networks for --view " + view +
                         " are missing (train them with `simip train detector|segmenter|"
                         "box-segmenter --view " +
                         view + "`; models/README.md)");
  }
  return learned::Plugin().make_perception(name, options, dir, models_dir, learned_completion);
}

}  // namespace simip::planner
