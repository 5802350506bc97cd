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

# mesh_fuzz: the mesh loader, the convex decomposition and the URDF import.
add_executable(mesh_fuzz mesh_fuzz.cc)
target_link_libraries(mesh_fuzz PRIVATE simip::import)
target_compile_options(mesh_fuzz PRIVATE ${SIMIP_FUZZ_FLAGS})
target_link_options(mesh_fuzz PRIVATE ${SIMIP_FUZZ_FLAGS})
simip_target_defaults(mesh_fuzz)

# Coverage and sanitizers in the code under test too, in the fuzz-only build tree.
if(SIMIP_FUZZ_ONLY)
  foreach(lib simip_core simip_spec simip_assets simip_import)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined
      -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  endforeach()
endif()
