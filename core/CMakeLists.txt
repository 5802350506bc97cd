add_library(simip_core
  camera.cc
  errors.cc
  grasp_geometry.cc
  io.cc
  json_doc.cc
  labels.cc
  plugin.cc
  rng.cc
  runtime.cc
  sha256.cc
  view.cc
)
add_library(simip::core ALIAS simip_core)
target_include_directories(simip_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(simip_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc opencv_imgcodecs ${CMAKE_DL_LIBS})
target_include_directories(simip_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
simip_target_defaults(simip_core)
