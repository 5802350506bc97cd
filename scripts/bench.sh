#!/usr/bin/env bash
# Micro benchmarks (Google Benchmark) and whole-system figures (simip bench), seeds printed.
set -euo pipefail
build=${1:-build}
"$build/bench/render_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
"$build/bench/planner_bench" --scenes 100 --benchmark_min_time=2
[ -x "$build/bench/dataset_bench" ] && "$build/bench/dataset_bench" || true
[ -x "$build/bench/learned_bench" ] && "$build/bench/learned_bench" || true
bash scripts/startup_bench.sh "$build"
