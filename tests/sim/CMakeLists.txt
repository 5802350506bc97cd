simip_test(core_test LABEL unit SOURCES camera_test.cc io_test.cc LIBS simip::core)
simip_test(world_test LABEL unit SOURCES world_test.cc judge_test.cc LIBS simip::sim)
simip_test(executor_test LABEL render SOURCES executor_test.cc LIBS simip::sim)
simip_test(render_test LABEL render SOURCES render_test.cc golden_test.cc ipm_test.cc LIBS simip::sim)
