# One GoogleTest executable per area; labels: unit, render, scenario, slow.
function(simip_test name)
  cmake_parse_arguments(T "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  # (imgcodecs: tests read and write images with OpenCV itself; simip loads it as a plugin)
  target_link_libraries(${name} PRIVATE ${T_LIBS} opencv_imgcodecs GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SIMIP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  simip_target_defaults(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(spec)
add_subdirectory(sim)
add_subdirectory(planner)
add_subdirectory(loop)
add_subdirectory(dataset)

# Every bundled scene with an `expect` block is a scenario test: `simip check` plans with simip,
# executes in physics and checks the expectation (headless).
file(GLOB SIMIP_SCENES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.json)
foreach(scene ${SIMIP_SCENES})
  file(READ ${scene} text)
  string(FIND "${text}" "\"expect\"" has_expect)
  if(has_expect GREATER -1)
    get_filename_component(stem ${scene} NAME_WE)
    add_test(NAME scenario.${stem}
      COMMAND simip check ${scene} --out ${PROJECT_BINARY_DIR}/scenario/${stem} --no-timing
              --method simip)
    set_tests_properties(scenario.${stem} PROPERTIES LABELS scenario TIMEOUT 120)
  endif()
endforeach()

# The example mesh scenes (they name their asset folder, assets/examples).
file(GLOB SIMIP_MESH_SCENES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/examples/*.json)
foreach(scene ${SIMIP_MESH_SCENES})
  get_filename_component(stem ${scene} NAME_WE)
  add_test(NAME scenario.examples.${stem}
    COMMAND simip check ${scene} --out ${PROJECT_BINARY_DIR}/scenario/examples/${stem}
            --no-timing --method simip)
  set_tests_properties(scenario.examples.${stem} PROPERTIES LABELS scenario TIMEOUT 180)
endforeach()

# The example planner passes the scenarios it is meant for (examples/planners/, its docstring),
# open loop and closed loop (simip-planner/3: it re-plans from every render).
set(SIMIP_EXAMPLE_PLANNER_SCENES two_objects three_objects rotation_needed design_example
    box_c_one_per_compartment)
list(TRANSFORM SIMIP_EXAMPLE_PLANNER_SCENES PREPEND ${PROJECT_SOURCE_DIR}/scenes/)
list(TRANSFORM SIMIP_EXAMPLE_PLANNER_SCENES APPEND .json)
foreach(variant "" "_closed_loop")
  set(flag "")
  if(variant)
    set(flag " --closed-loop")
  endif()
  add_test(NAME scenario.example_planner${variant}
    COMMAND simip check ${SIMIP_EXAMPLE_PLANNER_SCENES}
            --planner-cmd "python3 ${PROJECT_SOURCE_DIR}/examples/planners/one_per_compartment.py${flag}"
            --out ${PROJECT_BINARY_DIR}/scenario/example_planner${variant} --no-timing)
  set_tests_properties(scenario.example_planner${variant} PROPERTIES LABELS scenario TIMEOUT 300)
endforeach()

add_subdirectory(cli)
if(SIMIP_WITH_PYTHON)
  add_subdirectory(docs)
endif()

# A bounded libFuzzer run of the scene loader (clang build in build/fuzz).
add_test(NAME fuzz.scene_loader COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh)
set_tests_properties(fuzz.scene_loader PROPERTIES LABELS fuzz TIMEOUT 900
  ENVIRONMENT "BUILD_FUZZ=${PROJECT_BINARY_DIR}/fuzz;FUZZ_RUNS=20000")

# The Python module, with pytest (python3-pytest).
if(SIMIP_WITH_PYTHON)
  add_test(NAME python.env
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.env PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SIMIP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
