simip_test(loop_test LABEL render SOURCES loop_test.cc LIBS simip::loop)
