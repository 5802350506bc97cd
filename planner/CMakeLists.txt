add_library(simip_planner
  box_layout.cc
  imagination.cc
  learned/coco_eval.cc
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
target_link_libraries(simip_planner PUBLIC simip::core opencv_core opencv_imgproc opencv_photo
  opencv_imgcodecs)
simip_target_defaults(simip_planner)

# The learned perception (libtorch). Torch stays in learned/nets.cc and learned/train.cc; every
# header the rest of the project includes is torch-free.
if(SIMIP_WITH_TORCH)
  find_package(Torch REQUIRED)
  target_sources(simip_planner PRIVATE
    learned/completion.cc
    learned/completion_nets.cc
    learned/completion_train.cc
    learned/dataset.cc
    learned/ipm_correction.cc
    learned/learned_perception.cc
    learned/nets.cc
    learned/train.cc
  )
  target_link_libraries(simip_planner PRIVATE ${TORCH_LIBRARIES})
  target_compile_definitions(simip_planner PUBLIC SIMIP_HAVE_TORCH=1)
endif()
