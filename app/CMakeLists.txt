add_library(simip_app
  cli_common.cc
  cmd_assets.cc
  cmd_check.cc
  cmd_generate.cc
  cmd_loop.cc
  cmd_render.cc
  learned/plugin.cc
)
target_link_libraries(simip_app PUBLIC simip::loop simip::import CLI11::CLI11)
simip_target_defaults(simip_app)

# The program holds every simip library whole and exports their symbols: the torch plugin
# (below) is linked against none of them and finds the program's own copy of each when loaded.
add_executable(simip main.cc)
target_link_libraries(simip PRIVATE simip_app)
set(SIMIP_WHOLE)
foreach(lib simip_app simip_loop simip_planner simip_sim simip_import simip_spec simip_assets
    simip_core)
  list(APPEND SIMIP_WHOLE "$<TARGET_FILE:${lib}>")
endforeach()
target_link_options(simip PRIVATE "LINKER:--whole-archive" ${SIMIP_WHOLE}
  "LINKER:--no-whole-archive")
set_target_properties(simip PROPERTIES ENABLE_EXPORTS ON)
set_target_properties(simip PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
simip_target_defaults(simip)
target_compile_definitions(simip PRIVATE SIMIP_VERSION="${PROJECT_VERSION}")
target_compile_definitions(simip_app PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The torch plugin, libsimip_torch.so beside the program: the networks (planner/learned) and the
# train and eval commands (learned/). Only commands that run a network load it (core/plugin.h).
if(SIMIP_WITH_TORCH)
  add_library(simip_app_learned OBJECT
    learned/cmd_eval_completion.cc
    learned/cmd_eval_ipm.cc
    learned/cmd_learn.cc
    learned/plugin_entry.cc
  )
  target_link_libraries(simip_app_learned PUBLIC simip_app simip_learned)
  simip_target_defaults(simip_app_learned)
  add_library(simip_torch MODULE $<TARGET_OBJECTS:simip_learned>
    $<TARGET_OBJECTS:simip_app_learned>)
  target_link_libraries(simip_torch PRIVATE ${TORCH_LIBRARIES} opencv_core opencv_imgproc
    opencv_photo)
  set_target_properties(simip_torch PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  add_dependencies(simip simip_torch)
endif()
