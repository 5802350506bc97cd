add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE simip::sim simip_app benchmark::benchmark)
simip_target_defaults(render_bench)
set_target_properties(render_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
