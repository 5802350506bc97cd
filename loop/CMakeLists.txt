# simip::loop — closed loop (plan, execute in physics, compare), benchmark runner, reports.
add_library(simip_loop
  bench.cc
  closed_loop.cc
  expect.cc
  perception_audit.cc
  external_planner.cc
  metrics.cc
  planner_view.cc
  posedict_builder.cc
  report.cc
)
add_library(simip::loop ALIAS simip_loop)
target_link_libraries(simip_loop PUBLIC simip::sim simip::planner)
simip_target_defaults(simip_loop)
target_compile_definitions(simip_loop PRIVATE SIMIP_VERSION="${PROJECT_VERSION}")
