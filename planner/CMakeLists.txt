add_library(simip_planner
  imagination.cc
  observation.cc
  perception.cc
  plan_output.cc
  pose_dictionary.cc
  scene.cc
  search.cc
)
add_library(simip::planner ALIAS simip_planner)
target_link_libraries(simip_planner PUBLIC simip::core opencv_core opencv_imgproc opencv_photo
  opencv_imgcodecs)
simip_target_defaults(simip_planner)
