# scene_fuzz: libFuzzer target for the scene loader (clang only; see scripts/fuzz.sh).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "scene_fuzz needs clang (CXX=clang++); not built")
  return()
endif()

set(SIMIP_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -g)
add_executable(scene_fuzz scene_fuzz.cc)
target_link_libraries(scene_fuzz PRIVATE simip::spec)
target_compile_options(scene_fuzz PRIVATE ${SIMIP_FUZZ_FLAGS})
target_link_options(scene_fuzz PRIVATE ${SIMIP_FUZZ_FLAGS})
simip_target_defaults(scene_fuzz)

# Coverage and sanitizers in the code under test too, in the fuzz-only build tree.
if(SIMIP_FUZZ_ONLY)
  foreach(lib simip_core simip_spec)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
      -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  endforeach()
endif()
