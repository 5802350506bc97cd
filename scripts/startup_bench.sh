#!/usr/bin/env bash
# Whole-process start-up: `simip --version` (N runs) and `simip render` of the design example
# (M runs), each run a fresh process; prints the median wall time and the largest peak RSS.
#
#   scripts/startup_bench.sh [BUILD]     (N=20, M=5 by default)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
N=${N:-20}
M=${M:-5}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
measure() {  # label, runs, command...
  local label=$1 runs=$2
  shift 2
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$out/t" "$@" >/dev/null 2>&1
    cat "$out/t"
  done | sort -n | awk -v label="$label" -v n="$runs" '
    { wall[NR] = $1; if ($2 > rss) rss = $2 }
    END { printf "%s: median %.3f s wall over %d runs, peak RSS %.1f MiB\n", label,
          wall[int((n + 1) / 2)], n, rss / 1024 }'
}
measure "simip --version" "$N" "$build/simip" --version
measure "simip render scenes/design_example.json" "$M" \
  "$build/simip" render scenes/design_example.json --out "$out/render" --quiet
