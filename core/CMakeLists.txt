add_library(simip_core
  camera.cc
  errors.cc
  grasp_geometry.cc
  image_codecs.cc
  io.cc
  json_doc.cc
  labels.cc
  plugin.cc
  png_writer.cc
  rng.cc
  runtime.cc
  sha256.cc
  view.cc
)
add_library(simip::core ALIAS simip_core)
target_include_directories(simip_core PUBLIC ${PROJECT_SOURCE_DIR})
# libdeflate: the fast PNG path's compressor (png_writer.h).
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
target_link_libraries(simip_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  opencv_core opencv_imgproc ${CMAKE_DL_LIBS} PRIVATE ${LIBDEFLATE_LIBRARY})
target_include_directories(simip_core SYSTEM PRIVATE ${LIBDEFLATE_INCLUDE_DIR})
target_include_directories(simip_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
simip_target_defaults(simip_core)
target_compile_definitions(simip_core PRIVATE SIMIP_PLUGIN_DIR="${PROJECT_BINARY_DIR}")

# OpenCV's image files, loaded on first use (image_codecs.h): the program is not linked to
# libopencv_imgcodecs and the ~140 libraries it pulls in.
add_library(simip_codecs MODULE image_codecs_plugin.cc)
target_include_directories(simip_codecs PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(simip_codecs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(simip_codecs PRIVATE opencv_core opencv_imgcodecs)
set_target_properties(simip_codecs PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
simip_target_defaults(simip_codecs)
add_dependencies(simip_core simip_codecs)
