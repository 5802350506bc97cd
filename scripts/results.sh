#!/usr/bin/env bash
# Regenerates the figures of docs/results.md from the current code: every command the page
# gives beside a figure, section by section, each section's outputs under $OUT/<section>/ and
# its terminal output in $OUT/<section>.log. The page's figures are read from those files
# (results.md of each bench folder, the benchmarks' medians, the tests' printed figures).
#
#   scripts/results.sh --list            the sections and their commands, nothing run
#   scripts/results.sh [SECTION ...]     run these sections (default: all, in order)
#
# BUILD (default build) is the build folder, OUT (default out/results) the output folder.
# All of it takes about 3 hours on 2 cores (oracle5 about 45 min, each 240-scene learned bench
# 4–6 min, the benchmarks a few minutes each); the sections are independent except `stacks`,
# which reads oracle5's runs.
set -uo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=${OUT:-out/results}
S="$BUILD/simip"
B="$BUILD/bench"

# One function per section of docs/results.md; `cmd` runs (or, with --list, prints) a line.
cmd() {
  if [ "$LIST" = 1 ]; then
    echo "    $*"
  else
    echo "\$ $*"
    "$@"
  fi
}

oracle5() {  # Closed loop, oracle perception: the paper's protocol
  cmd "$S" bench --scene-set paper --folds 5 --scenes 240 --seed 1 \
    --methods simip,simip-greedy,best-first,random --jobs 2 --out "$OUT/paper5"
  # the restarts' ablation: dfs as one run
  cmd "$S" bench --scene-set paper --folds 5 --scenes 240 --seed 1 \
    --methods simip-norestart --jobs 2 --no-timing --out "$OUT/paper5_norestart"
}
fold0() {  # the 240 scenes of fold 0, simip alone, and its whole-process time
  cmd /usr/bin/time -f "%e s wall" "$S" bench --scene-set paper --scenes 240 --seed 1 \
    --methods simip --jobs 2 --no-timing --out "$OUT/fold0"
}
noise() {  # execution noise on the gripper
  cmd "$S" bench --scene-set paper --scenes 40 --seed 11 --methods simip,best-first \
    --exec-noise-sweep 0,2,5,10 --jobs 2 --out "$OUT/noise"
}
learned() {  # learned perception in the loop, and its time per scene
  for p in learned learned-rgbd; do
    cmd "$S" bench --perception "$p" --scene-set paper --scenes 240 --seed 1 --methods simip \
      --jobs 2 --out "$OUT/learned240_$p"
  done
  cmd "$B/learned_bench" --benchmark_filter=Perception
}
ipm_view() {  # planning on the top view made from the side cameras (§VI)
  for seed in 1 2; do
    for view in top ipm-corrected; do
      cmd "$S" bench --perception learned --view "$view" --scene-set paper --scenes 240 \
        --seed "$seed" --methods simip --jobs 2 --out "$OUT/view_${view}_$seed"
    done
  done
  # The run the page points at: planner_view.png beside step_00.png.
  cmd "$S" run paper:1:9 --perception learned --view ipm-corrected --out "$OUT/dbg9"
}
stacks() {  # the completion ablation on the scenes that start with a stack (needs oracle5)
  cmd python3 scripts/stack_ablation.py "$OUT/paper5" --out "$OUT/stacks"
  cmd python3 scripts/ablation.py "$OUT/stacks"
}
check() {  # the scenario suite's wall time, three runs
  for i in 1 2 3; do
    cmd /usr/bin/time -f "%e s wall" "$S" check scenes/ --jobs 2 --no-timing
  done
}
speed() {  # renderer, physics, planner; simip render as a whole process, five runs
  cmd "$B/render_bench" --benchmark_min_time=2 --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true
  for i in 1 2 3 4 5; do
    cmd /usr/bin/time -f "%e s wall, %M KB peak" "$S" render scenes/design_example.json \
      --out "$OUT/render" --quiet
  done
  cmd "$B/planner_bench" --scenes 100
}
meshes() {  # your own objects: the mesh figures, the example scenes, import and render speed
  cmd "$BUILD/tests/sim/mesh_asset_test"
  cmd "$S" check scenes/examples/mesh_objects.json scenes/examples/apple_in_mug.json \
    --no-timing
  cmd "$B/asset_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
  cmd "$B/render_bench" --benchmark_filter='RenderTop/1024/1' --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true
}

SECTIONS=(oracle5 fold0 noise learned ipm_view stacks check speed meshes)
LIST=0
if [ "${1:-}" = "--list" ]; then
  LIST=1
  shift
fi
chosen=("$@")
[ ${#chosen[@]} -eq 0 ] && chosen=("${SECTIONS[@]}")
for s in "${chosen[@]}"; do
  if ! printf '%s\n' "${SECTIONS[@]}" | grep -qx "$s"; then
    echo "error: unknown section '$s' (${SECTIONS[*]})" >&2
    exit 2
  fi
done
if [ "$LIST" = 0 ] && [ ! -x "$S" ]; then
  echo "error: $S is missing: make build first" >&2
  exit 2
fi
mkdir -p "$OUT"
failed=0
for s in "${chosen[@]}"; do
  if [ "$LIST" = 1 ]; then
    echo "$s:"
    "$s"
    continue
  fi
  echo "== $s (log: $OUT/$s.log)"
  if ! "$s" > "$OUT/$s.log" 2>&1; then
    echo "   FAILED: see $OUT/$s.log"
    failed=1
  fi
done
exit $failed
