#!/usr/bin/env bash
# The closed-loop demo: plan on the render of a bundled scene, execute the plan in physics,
# compare imagination with what happened.
set -euo pipefail
build=${1:-build}
scene=scenes/five_objects.json
out=out/demo
"$build/simip" run "$scene" --out "$out" --quiet
python3 - "$out" <<'PY' 2>/dev/null || cat "$out/run.json" | head -20
import json, sys
out = sys.argv[1]
r = json.load(open(out + "/run.json"))
ok = sum(s["executed_ok"] for s in r["steps"])
print(f"plan: {r['plan']['status']}, {len(r['plan']['steps'])} steps in {r['plan']['timing_ms']['total']:.0f} ms; "
      f"imagined success {r['imagined_success']}")
print(f"executed in physics: {ok}/{len(r['steps'])} steps as planned, executed success {r['executed_success']}"
      + (f" ({r['failure_class']})" if r['failure_class'] else ""))
print(f"images: {out}/step_00.png ... {out}/compare_step_{len(r['steps'])}.png; report: {out}/report.html")
PY
