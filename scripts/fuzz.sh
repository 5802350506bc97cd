#!/usr/bin/env bash
# Builds the scene-loader fuzz target with clang (libFuzzer + ASan + UBSan) in build-fuzz/ and
# runs it for a bounded number of inputs on a copy of tests/fuzz/corpus. Exits non-zero on a
# crash; the crashing input is kept in build-fuzz/fuzz-artifacts/.
#   FUZZ_RUNS=20000 (default)  BUILD_FUZZ=build-fuzz (default)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_FUZZ:-$root/build-fuzz}"
runs="${FUZZ_RUNS:-20000}"
lock=/tmp/simip-build.lock

CXX=clang++ flock "$lock" cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSIMIP_FUZZ_ONLY=ON >/dev/null
flock "$lock" cmake --build "$build" --target scene_fuzz mesh_fuzz -j 2 >/dev/null

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp -r "$root/tests/fuzz/corpus" "$work/corpus"
artifacts="$build/fuzz-artifacts"
mkdir -p "$artifacts"

# The asset catalogue comes from the source tree unless SIMIP_ASSETS says otherwise.
status=0
"$build/tests/fuzz/scene_fuzz" -runs="$runs" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -dict="$root/tests/fuzz/scene.dict" -artifact_prefix="$artifacts/" "$work/corpus" \
  >"$build/fuzz.log" 2>&1 || status=$?
if [ "$status" -ne 0 ]; then
  tail -n 40 "$build/fuzz.log" >&2
  echo "fuzz: scene_fuzz failed (exit $status); input kept in $artifacts" >&2
  exit 1
fi
echo "fuzz: $(grep -E '^Done [0-9]+ runs' "$build/fuzz.log" || echo "$runs runs") — no crash"

# The mesh loaders (Assimp's formats, the convex decomposition, URDF import).
mesh_runs="${FUZZ_MESH_RUNS:-600}"
cp -r "$root/tests/fuzz/mesh_corpus" "$work/mesh_corpus"
status=0
"$build/tests/fuzz/mesh_fuzz" -runs="$mesh_runs" -max_len=8192 -timeout=20 -rss_limit_mb=2048 \
  -artifact_prefix="$artifacts/mesh-" "$work/mesh_corpus" >"$build/mesh_fuzz.log" 2>&1 || status=$?
if [ "$status" -ne 0 ]; then
  tail -n 40 "$build/mesh_fuzz.log" >&2
  echo "fuzz: mesh_fuzz failed (exit $status); input kept in $artifacts" >&2
  exit 1
fi
echo "fuzz: mesh $(grep -E '^Done [0-9]+ runs' "$build/mesh_fuzz.log" || echo "$mesh_runs runs") — no crash"
