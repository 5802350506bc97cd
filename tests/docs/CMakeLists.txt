# The README's commands, as written there (scaled down), in one test (label docs).
add_test(NAME docs.readme
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.py $<TARGET_FILE:simip>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(docs.readme PROPERTIES LABELS docs TIMEOUT 900)
