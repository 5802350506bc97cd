simip_test(planner_test LABEL unit
  SOURCES
    layers_test.cc
    output_test.cc
    search_test.cc
    synthetic_scene.cc
    validity_test.cc
    wall_test.cc
  LIBS simip::planner)
