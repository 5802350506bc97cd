#!/usr/bin/env bash
# The closed-loop demo: plan on the render of a bundled multi-step scene, execute the plan in
# physics, compare imagination with what happened. Prints a three-line summary.
set -euo pipefail
build=${1:-build}
"$build/simip" run scenes/six_objects.json --method simip --out out/demo
