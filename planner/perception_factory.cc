#include "planner/perception_factory.h"

#include "core/errors.h"
#ifdef SIMIP_HAVE_TORCH
#include "planner/learned/learned_perception.h"
#endif

namespace simip::planner {

std::unique_ptr<Perception> MakePerception(const std::string& name,
                                           const PerceptionOptions& options,
                                           const std::string& models_dir) {
  if (name == "oracle") return std::make_unique<OraclePerception>(options);
  if (name == "learned" || name == "learned-rgbd" || name == "learned-flat") {
#ifdef SIMIP_HAVE_TORCH
    return std::make_unique<learned::LearnedPerception>(
        std::make_shared<const learned::LearnedModels>(models_dir), options, name == "learned-rgbd",
        name != "learned-flat");
#else
    (void)models_dir;
    throw InputError("--perception", 0, "",
                     "'" + name + "' needs libtorch: this build has SIMIP_WITH_TORCH=OFF");
#endif
  }
  throw InputError(
      "--perception", 0, "",
      "unknown perception '" + name + "' (oracle, learned, learned-rgbd, learned-flat)");
}

}  // namespace simip::planner
