#!/usr/bin/env bash
# Bring your own plan or planner: `simip execute` repeats a run from its plan.json; the
# example planner is benchmarked over the JSON-lines protocol; a crashing, silent, garbled or
# slow planner is the run's failure class planner_error and the bench goes on.
set -uo pipefail
simip=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/check_lib.sh"
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print($2)" "$1"; }

# execute: simip's own plan, run again through the executor, ends in the same physics state.
scene="$src/scenes/three_objects.json"
"$simip" run "$scene" --out "$work/run" --quiet --no-timing
"$simip" execute "$scene" --plan "$work/run/plan.json" --out "$work/exec" --quiet --no-timing
check "execute exit 0" "[ $? -eq 0 ]"
# plan.json keeps points to 0.1 mm, so the physics may differ in the last digits: the same
# outcome per step and every object within 2 mm of where the run left it.
check "execute reaches the run's final state" "python3 -c '
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
same = a[\"executed_success\"] == b[\"executed_success\"] and [(s[\"executed_ok\"], s[\"ended_in\"]) for s in a[\"steps\"]] == [(s[\"executed_ok\"], s[\"ended_in\"]) for s in b[\"steps\"]]
near = all(max(abs(x[\"X_WO\"][i][3] - y[\"X_WO\"][i][3]) for i in range(3)) < 0.002 for x, y in zip(a[\"final_state\"], b[\"final_state\"]))
sys.exit(0 if same and near and a[\"steps\"] else 1)' '$work/run/run.json' '$work/exec/run.json'"
check "execute names its method" "[ \"\$(json '$work/exec/run.json' 'd[\"method\"]')\" = execute ]"
# A plan from elsewhere imagines nothing: every executed step still gets its render (with the
# grasp and place markers), and the report gives each object's verdict.
n_steps=$(json "$work/exec/run.json" 'len(d["steps"])')
check "execute: one actual_step image per executed step" \
  "[ \$(ls '$work/exec'/actual_step_*.png | wc -l) -eq $n_steps ] && [ ! -e '$work/exec/compare_step_01.png' ]"
check "run: compare images, no actual_step images" \
  "[ -e '$work/run/compare_step_01.png' ] && [ -z \"\$(ls '$work/run' | grep actual_step_)\" ]"
check "report.html: every object's verdict" \
  "grep -q 'Objects at the end (strict judge)' '$work/exec/report.html' && [ \$(grep -o '<td>packed</td>\\|not packed: ' '$work/exec/report.html' | wc -l) -eq 3 ]"
# A hand-written plan: a grasp point where nothing is is a physical outcome, not an error.
cat > "$work/miss.json" <<'J'
{"steps": [{"grasp_world": [0.45, 0.35, 0.0], "place_gripper_world": [0.0, 0.0, 0.005],
            "place_world": [0.0, 0.0, 0.005]}]}
J
"$simip" execute "$scene" --plan "$work/miss.json" --out "$work/miss" --quiet --no-timing
check "a missed grasp is physics:grasp_missed" \
  "[ \"\$(json '$work/miss/run.json' 'd[\"failure_class\"]')\" = physics:grasp_missed ]"
# Malformed plans: file:line and exit 2, nothing written.
printf '{"steps": [\n  {"grasp_world": [0.1, 0.2, 0.0], "flip": true,\n   "release_height_m": 0.5}]}\n' > "$work/bad.json"
"$simip" execute "$scene" --plan "$work/bad.json" --out "$work/bad" --quiet 2>"$work/err"
check "bad plan exits 2" "[ $? -eq 2 ]"
check "bad plan names file:line and the field" \
  "grep -q 'bad.json:2: steps\[0\].place_gripper_world' '$work/err' && grep -q 'bad.json:2: steps\[0\].flip_axis' '$work/err' && grep -q 'bad.json:3: steps\[0\].release_height_m' '$work/err'"
# A plan from before the gripper (the object's centre only): a clear error, with the way out.
printf '{"format": "simip-plan/1",\n "steps": [\n  {"grasp_world": [0.1, 0.2, 0.0], "place_world": [0.0, 0.0, 0.005]}]}\n' > "$work/old.json"
"$simip" execute "$scene" --plan "$work/old.json" --out "$work/old" --quiet 2>"$work/err"
check "old plan exits 2 naming format and place_gripper_world" \
  "[ $? -eq 2 ] && grep -q 'old.json:1: format' '$work/err' && grep -q 'old.json:3: steps\[0\].place_gripper_world: missing.*object_world' '$work/err'"
# A plan that states what it believed instead: the target derived as a robot would.
printf '{"steps": [{"grasp_world": [0.45, 0.35, 0.0], "object_world": [0.45, 0.35, 0.0],\n  "place_world": [0.0, 0.0, 0.005], "rotate_deg": 12.5}]}\n' > "$work/derived.json"
"$simip" execute "$scene" --plan "$work/derived.json" --out "$work/derived" --quiet --no-timing
check "object_world + place_world is accepted" "[ $? -eq 0 ] && [ -e '$work/derived/run.json' ]"
check "bad plan writes nothing" "[ ! -e '$work/bad/run.json' ]"
printf '{"steps": [], "colour": 1}\n' > "$work/unknown.json"
"$simip" execute "$scene" --plan "$work/unknown.json" --out "$work/unknown" --quiet 2>"$work/err"
check "unknown key exits 2" "[ $? -eq 2 ] && grep -q 'colour' '$work/err'"

# The example planner over the protocol, beside simip, on the same scenes.
planner="python3 $src/examples/planners/one_per_compartment.py"
"$simip" bench --scenes 6 --seed 3 --planner-cmd "$planner" --planner-name opc \
  --methods opc,simip --out "$work/bench" --quiet --no-timing
check "bench with --planner-cmd exit 0" "[ $? -eq 0 ]"
check "every external run planned (no planner_error)" "python3 -c '
import glob, json, sys
runs = [json.load(open(f)) for f in glob.glob(sys.argv[1] + \"/runs/*_opc.json\")]
ok = len(runs) == 6 and all(r[\"failure_class\"] != \"planner_error\" and r[\"method\"] == \"opc\" for r in runs)
sys.exit(0 if ok and sum(r[\"executed_success\"] for r in runs) >= 1 else 1)' '$work/bench'"
check "results.md has both methods" "grep -q '^| opc |' '$work/bench/results.md' && grep -q '^| simip |' '$work/bench/results.md'"
check "a planner that imagines nothing: n/a, not 0.000" "grep -q '^| opc | 0 | n/a | n/a | n/a / n/a | n/a |' '$work/bench/results.md'"
check "no scratch files left" "[ -z \"\$(ls -A '$work/bench/.planner' 2>/dev/null)\" ]"
"$simip" run "$scene" --planner-cmd "$planner" --out "$work/ext" --quiet --no-timing
check "run --planner-cmd keeps the observation" \
  "[ -s '$work/ext/planner/observation/depth.f32' ] && [ -s '$work/ext/planner/observation/instance.pgm' ] && [ ! -e '$work/ext/planner/observation/class.pgm' ]"

# Planners that misbehave: planner_error with a reason, never a crash of the bench.
bad_planner() {  # name, command, expected text in planner_error
  "$simip" bench --scenes 2 --seed 4 --planner-cmd "$2" --planner-timeout 2 \
    --out "$work/b_$1" --quiet --no-timing
  check "$1: bench exit 0" "[ $? -eq 0 ]"
  check "$1: planner_error ($3)" "python3 -c '
import glob, json, sys
runs = [json.load(open(f)) for f in glob.glob(sys.argv[1] + \"/runs/*.json\")]
sys.exit(0 if len(runs) == 2 and all(r[\"failure_class\"] == \"planner_error\" and sys.argv[2] in r[\"planner_error\"] and not r[\"steps\"] for r in runs) else 1)' '$work/b_$1' '$3'"
}
bad_planner crash "echo oops >&2; exit 3" "exited with status 3 before sending its hello line (its stderr: oops)"
bad_planner garbage "echo not json" "malformed hello line"
bad_planner slow "sleep 30" "timeout waiting for its hello line"
bad_planner noproto "echo '{\"channels\": []}'" "protocol"
bad_planner oldproto "echo '{\"protocol\": \"simip-planner/1\"}'" "simip-planner/2"
bad_planner badplan "echo '{\"protocol\": \"simip-planner/2\"}'; read l; echo '{\"plan\": {\"steps\": [{}]}}'" "invalid plan"
bad_planner says "echo '{\"protocol\": \"simip-planner/2\"}'; read l; echo '{\"error\": \"no idea\"}'" "the planner reported: no idea"
# simip check with an outside planner: the example solves one apple; a crashing one fails the
# scenario with planner_error in the JUnit XML.
"$simip" check "$src/scenes/one_object.json" --planner-cmd "$planner" --no-timing >"$work/check_ok.txt"
check "check --planner-cmd passes one_object" "[ $? -eq 0 ] && grep -q 'external' '$work/check_ok.txt'"
"$simip" check "$src/scenes/one_object.json" --planner-cmd "exit 1" --junit "$work/junit.xml" \
  --no-timing >"$work/check_bad.txt"
check "check with a crashing planner exits 1" "[ $? -eq 1 ]"
check "JUnit failure type is planner_error" "python3 -c '
import sys, xml.etree.ElementTree as ET
f = ET.parse(sys.argv[1]).getroot().find(\"testsuite/testcase/failure\")
sys.exit(0 if f is not None and f.get(\"type\") == \"planner_error\" else 1)' '$work/junit.xml'"
check "planner_error is a failure class in results.md" "grep -q 'planner_error 2' '$work/b_crash/results.md'"

# Closed loop (simip-planner/3): after every executed step the planner gets the new render and
# answers with a plan, one step, "continue" or "done". A scripted planner: its first plan has
# two steps (the example's for three_objects), then it says continue, then done.
first="$work/cl_first.json"
"$simip" plan "$scene" --out "$work/cl_plan" --quiet
python3 -c "
import json, sys
p = json.load(open('$work/cl_plan/plan.json'))
json.dump({'status': 'solved', 'steps': p['steps'][:2]}, open('$first', 'w'))"
cat > "$work/scripted.py" <<PY
import json, sys
print(json.dumps({"protocol": "simip-planner/3", "channels": []}), flush=True)
log = open("$work/cl_requests.txt", "w")
for line in sys.stdin:
    r = json.loads(line)
    log.write("%s %s\\n" % (r["type"], r.get("executed", 0))); log.flush()
    if r["type"] == "plan":
        print(json.dumps({"plan": json.load(open("$first"))}), flush=True)
    elif r["executed"] == 1:
        print(json.dumps({"continue": True}), flush=True)
    else:
        print(json.dumps({"done": True}), flush=True)
PY
"$simip" run "$scene" --planner-cmd "python3 $work/scripted.py" --out "$work/cl" --quiet --no-timing
check "closed loop: two steps executed, the planner asked after each" "[ \"\$(json '$work/cl/run.json' \"len(d['steps'])\")\" = 2 ] && [ \"\$(cat '$work/cl_requests.txt' | tr '\\n' ,)\" = 'plan 0,observe 1,observe 2,' ]"
check "closed loop: each observation kept" "[ -s '$work/cl/planner/observation_01/rgb.ppm' ] && [ -s '$work/cl/planner/observation_02/rgb.ppm' ]"
sed -i 's/{"done": True}/{"error": "lost track"}/' "$work/scripted.py"
"$simip" run "$scene" --planner-cmd "python3 $work/scripted.py" --out "$work/cl_err" --quiet --no-timing 2>/dev/null
check "closed loop: an error after a step is planner_error, exit 1" "[ $? -eq 1 ] && [ \"\$(json '$work/cl_err/run.json' \"d['failure_class']\")\" = planner_error ]"
printf 'import json\nprint(json.dumps({"protocol": "simip-planner/1"}), flush=True)\n' > "$work/old.py"
"$simip" run "$scene" --planner-cmd "python3 $work/old.py" --out "$work/cl_old" --quiet --no-timing 2>/dev/null
check "simip-planner/1 is refused naming /2 and /3" "grep -q 'simip-planner/2.*simip-planner/3' '$work/cl_old/run.json'"

# Reports to debug from: plan.json says how much the search did; report.html shows the tree at
# its own size (a PNG, not squeezed to the page).
"$simip" plan "$src/scenes/three_objects.json" --out "$work/p3" --quiet
check "plan.json has nodes and checks" "python3 -c \"
import json; p = json.load(open('$work/p3/plan.json'))
assert p['nodes'] >= 3 and p['checks'] > p['nodes'] and 'imagined_success' in p, p.keys()\""
"$simip" run "$src/scenes/three_objects.json" --out "$work/r3" --quiet --no-timing
check "report.html embeds tree.png at its own width" "python3 -c \"
import struct
w = struct.unpack('>I', open('$work/r3/tree.png', 'rb').read()[16:20])[0]
html = open('$work/r3/report.html').read()
assert 'width:%dpx;max-width:none' % w in html and 'data:image/png;base64' in html, w\""
finish
