add_library(simip_planner
  box_layout.cc
  imagination.cc
  learned/coco_eval.cc
  learned/plugin.cc
  model_depth.cc
  observation.cc
  perception.cc
  perception_factory.cc
  plan_input.cc
  plan_output.cc
  pose_dictionary.cc
  scene.cc
  search.cc
)
add_library(simip::planner ALIAS simip_planner)
target_link_libraries(simip_planner PUBLIC simip::core opencv_core opencv_imgproc opencv_photo)
simip_target_defaults(simip_planner)

# The learned parts (libtorch): an object library, built into the torch plugin with the app's
# train and eval commands (app/CMakeLists.txt; loaded on first use, core/plugin.h) and linked
# directly by the networks' own tests and benchmarks. Every header the rest of the project
# includes is torch-free; the rest reaches the networks through learned/plugin.h.
if(SIMIP_WITH_TORCH)
  add_library(simip_learned OBJECT
    learned/completion.cc
    learned/completion_nets.cc
    learned/completion_train.cc
    learned/dataset.cc
    learned/ipm_correction.cc
    learned/learned_perception.cc
    learned/nets.cc
    learned/plugin_entry.cc
    learned/train.cc
  )
  target_link_libraries(simip_learned PUBLIC simip::planner ${TORCH_LIBRARIES})
  simip_target_defaults(simip_learned)
endif()
