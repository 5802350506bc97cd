simip_test(loop_test LABEL render SOURCES loop_test.cc LIBS simip::loop)
simip_test(metrics_test LABEL unit SOURCES metrics_test.cc LIBS simip::loop)
simip_test(box_layout_test LABEL render SOURCES box_layout_test.cc LIBS simip::loop)
simip_test(user_posedict_test LABEL render SOURCES user_posedict_test.cc LIBS simip::loop)
