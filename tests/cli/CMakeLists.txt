# End-to-end tests of the simip binary: exit codes, error lines, determinism, files written.
add_test(NAME cli.end_to_end
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:simip> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/work)
# (Under the sanitizers each of its processes runs two to three times slower.)
set(end_to_end_timeout 300)
if(SIMIP_SANITIZE)
  set(end_to_end_timeout 900)
endif()
set_tests_properties(cli.end_to_end PROPERTIES LABELS render TIMEOUT ${end_to_end_timeout})
add_test(NAME cli.check
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_test.sh $<TARGET_FILE:simip> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/check)
set_tests_properties(cli.check PROPERTIES LABELS render TIMEOUT 300)
add_test(NAME cli.planner
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/planner_test.sh $<TARGET_FILE:simip> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/planner)
set_tests_properties(cli.planner PROPERTIES LABELS render TIMEOUT 600)
# generate -> train -> eval -> plan with a class of the assets' own (the networks: libtorch).
if(SIMIP_WITH_TORCH)
  add_test(NAME cli.classes_recipe
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/classes_recipe_test.sh $<TARGET_FILE:simip>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/classes_recipe)
  set_tests_properties(cli.classes_recipe PROPERTIES LABELS render TIMEOUT 300)
endif()
# Start-up: no libtorch or Mesa for commands that do not need them; a missing plugin is exit 2.
if(SIMIP_WITH_TORCH)
  add_test(NAME cli.startup
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/startup_test.sh $<TARGET_FILE:simip>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/startup)
  set_tests_properties(cli.startup PROPERTIES LABELS render TIMEOUT 300)
endif()
