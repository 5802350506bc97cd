simip_test(planner_test LABEL unit
  SOURCES
    layers_test.cc
    output_test.cc
    search_test.cc
    synthetic_scene.cc
    validity_test.cc
    wall_test.cc
  LIBS simip::planner)

# COCO detection AP (no torch).
simip_test(coco_eval_test LABEL unit
  SOURCES coco_eval_test.cc
  LIBS simip::planner)

# The learned perception: shipped weights on bundled renders, bad weight files (libtorch).
if(SIMIP_WITH_TORCH)
  simip_test(learned_test LABEL unit
    SOURCES learned_test.cc
    LIBS simip_learned)
  add_dependencies(learned_test simip)
  simip_test(ipm_correction_test LABEL unit
    SOURCES ipm_correction_test.cc
    LIBS simip::loop simip_learned)
  add_dependencies(ipm_correction_test simip)
  # Completion: the partial convolution and spectral norm are tested on tensors.
  simip_test(completion_test LABEL unit
    SOURCES completion_test.cc
    LIBS simip::loop simip_learned)
  add_dependencies(completion_test simip)
  simip_test(nets_test LABEL unit
    SOURCES nets_test.cc
    LIBS simip::loop simip_learned)
endif()
