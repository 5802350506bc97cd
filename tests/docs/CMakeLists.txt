# The README's commands, as written there (scaled down), in one test (label docs).
add_test(NAME docs.readme
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.py $<TARGET_FILE:simip>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(docs.readme PROPERTIES LABELS docs TIMEOUT 900)
# Every other page's commands the same way (docs/*.md; models/README.md's hour-long training
# recipes aside).
file(GLOB SIMIP_DOC_PAGES RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/docs/*.md)
add_test(NAME docs.pages
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_test.py $<TARGET_FILE:simip>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/pages ${SIMIP_DOC_PAGES})
set_tests_properties(docs.pages PROPERTIES LABELS docs TIMEOUT 900)
# scripts/results.sh runs every command docs/results.md quotes beside a figure.
add_test(NAME docs.results_script
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/results_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.results_script PROPERTIES LABELS docs TIMEOUT 60)
