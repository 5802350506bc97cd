simip_test(dataset_test LABEL unit SOURCES coco_test.cc generator_test.cc LIBS simip::sim)

# Command line of generate / merge / verify: exit codes and messages.
add_test(NAME dataset.cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/generate_cli_test.sh $<TARGET_FILE:simip>
          ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(dataset.cli PROPERTIES LABELS unit TIMEOUT 300)

# A one-node Slurm cluster on localhost runs a 4-task array; merged = single process.
# Skips (exit 77, shown as "Skipped" by ctest) when it cannot run here.
add_test(NAME dataset.slurm
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:simip>
          ${CMAKE_CURRENT_BINARY_DIR}/slurm_work)
set_tests_properties(dataset.slurm PROPERTIES LABELS slurm TIMEOUT 600 SKIP_RETURN_CODE 77)

# `generate --format coco,bop` read with bop_toolkit's loaders (bop_inout.py, vendored): masks,
# visible masks and depth against the PLY models rasterised in their GT poses. Debian's
# interpreter, where python3-numpy, -imageio and -pil live.
add_test(NAME dataset.bop
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bop_test.py $<TARGET_FILE:simip>
          ${CMAKE_CURRENT_BINARY_DIR}/bop_work)
set_tests_properties(dataset.bop PROPERTIES LABELS unit TIMEOUT 600)
