add_executable(spec_test
  asset_test.cc
  json_doc_test.cc
  mesh_cache_test.cc
  mesh_input_test.cc
  packability_test.cc
  random_scene_test.cc
  scene_test.cc
)
target_link_libraries(spec_test PRIVATE simip::spec opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(spec_test PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
simip_target_defaults(spec_test)
gtest_discover_tests(spec_test PROPERTIES LABELS unit)

add_executable(import_test import_test.cc)
target_link_libraries(import_test PRIVATE simip::import opencv_imgcodecs GTest::gtest_main)
target_compile_definitions(import_test PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
simip_target_defaults(import_test)
gtest_discover_tests(import_test PROPERTIES LABELS unit)
