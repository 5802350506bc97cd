add_library(simip_app
  cli_common.cc
  cmd_assets.cc
  cmd_check.cc
  cmd_eval_completion.cc
  cmd_eval_ipm.cc
  cmd_generate.cc
  cmd_learn.cc
  cmd_loop.cc
  cmd_render.cc
)
target_link_libraries(simip_app PUBLIC simip::loop simip::import CLI11::CLI11)
simip_target_defaults(simip_app)

add_executable(simip main.cc)
target_link_libraries(simip PRIVATE simip_app)
set_target_properties(simip PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
simip_target_defaults(simip)
target_compile_definitions(simip PRIVATE SIMIP_VERSION="${PROJECT_VERSION}")
target_compile_definitions(simip_app PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
