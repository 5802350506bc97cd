# Google Benchmark binaries in build/bench/. OWN_MAIN: the file has its own main() (extra
# arguments); the others share bench_main.cc.
function(simip_bench name)
  cmake_parse_arguments(B "OWN_MAIN" "" "" ${ARGN})
  if(B_OWN_MAIN)
    add_executable(${name} ${name}.cc)
  else()
    add_executable(${name} ${name}.cc bench_main.cc)
  endif()
  target_link_libraries(${name} PRIVATE simip::loop benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE SIMIP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  simip_target_defaults(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

simip_bench(render_bench)
simip_bench(planner_bench OWN_MAIN)
simip_bench(dataset_bench)
