# One GoogleTest executable per area; labels: unit, render, scenario, slow.
function(simip_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SIMIP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  simip_target_defaults(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(spec)
add_subdirectory(sim)
add_subdirectory(planner)
