#!/usr/bin/env bash
# CLI contract: exit 0/1/2, `error: file:line: field: what` on bad input, byte-identical
# outputs for the same seed, atomic outputs (no temporary files left).
set -uo pipefail
simip=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/check_lib.sh"

# Bad usage and bad input: exit 2 with one error line.
"$simip" render "$src/tests/data/scenes/does_not_exist.json" --out "$work/x" 2>"$work/err" >/dev/null
check "missing scene exits 2" "[ $? -eq 2 ]"
check "missing scene message" "grep -q '^error: .*does_not_exist.json: no such file' '$work/err'"
printf '{"format": "simip-scene/1",\n "box": {"asset": "box_z", "x": 0, "y": 0}, "objects": []}\n' > "$work/bad.json"
"$simip" render "$work/bad.json" --out "$work/x" 2>"$work/err" >/dev/null
check "unknown asset exits 2" "[ $? -eq 2 ]"
check "unknown asset says file:line: field" "grep -q '^error: .*bad.json:2: box.asset: ' '$work/err'"
head -c 300 /dev/urandom > "$work/garbage.json"
"$simip" plan "$work/garbage.json" --out "$work/x" 2>"$work/err" >/dev/null
check "garbage exits 2" "[ $? -eq 2 ]"
check "garbage has an error line" "grep -q '^error: ' '$work/err'"
"$simip" bench --scenes 0 --out "$work/x" 2>"$work/err" >/dev/null
check "bad flag exits 2" "[ $? -eq 2 ]"
"$simip" run --method nonsense "$src/scenes/one_object.json" --out "$work/x" 2>"$work/err" >/dev/null
check "unknown method exits 2" "[ $? -eq 2 ] && grep -q '^error: --method' '$work/err'"
"$simip" frobnicate 2>/dev/null >/dev/null
check "unknown command exits 2" "[ $? -eq 2 ]"

# render writes every file of docs/outputs.md.
"$simip" render "$src/scenes/design_example.json" --out "$work/render" --quiet
check "render exit 0" "[ $? -eq 0 ]"
for f in top/rgb.png top/depth.png top/instance.png top/class.png top/affordance.png \
         top/amodal/2.png side0/rgb.png side3/instance.png ipm/rgb.png ipm/instance.png \
         labels.json; do
  check "render wrote $f" "[ -s '$work/render/$f' ]"
done
check "no temporary files" "[ -z \"\$(find '$work/render' -name '*.tmp.*')\" ]"

# Same seed, same inputs: byte-identical outputs.
for i in 1 2; do
  "$simip" run --random-scene --seed 17 --out "$work/run$i" --quiet --no-timing
  check "run $i exit 0" "[ $? -eq 0 ]"
done
check "run outputs identical" "diff -r '$work/run1' '$work/run2' >/dev/null"
check "run.json has the keys" "grep -q '\"executed_success\"' '$work/run1/run.json' && grep -q '\"mask_iou\"' '$work/run1/run.json'"
# --scale on run and check, as on render, bench and generate.
"$simip" run "$src/scenes/two_objects.json" --scale 0.5 --out "$work/run_half" --quiet --no-timing
check "run --scale 0.5: half-size renders" "python3 -c '
import struct, sys; b = open(sys.argv[1], \"rb\").read(); sys.exit(0 if struct.unpack(\">II\", b[16:24]) == (512, 384) else 1)' '$work/run_half/final.png'"
"$simip" check "$src/scenes/two_objects.json" --scale 0.5 > /dev/null
check "check --scale 0.5 exit 0" "[ $? -eq 0 ]"
"$simip" plan "$src/scenes/three_objects.json" --seed 3 --out "$work/plan1" --quiet --no-timing
"$simip" plan "$src/scenes/three_objects.json" --seed 3 --out "$work/plan2" --quiet --no-timing
check "plan outputs identical" "diff -r '$work/plan1' '$work/plan2' >/dev/null"
for search in greedy dfs best-first random; do
  "$simip" plan "$src/scenes/three_objects.json" --search $search --out "$work/plan_$search" --quiet
  check "plan --search $search exit 0" "[ $? -eq 0 ] && grep -q '\"method\": \"$search\"' '$work/plan_$search/plan.json'"
done
check "plan.txt is Algorithm 1" "grep -q '^Grasp(' '$work/plan1/plan.txt' && grep -q '^Place_at(' '$work/plan1/plan.txt'"

# Shards merged = one process.
"$simip" bench --scenes 6 --seed 5 --methods simip,random --out "$work/all" --quiet --no-timing
check "bench exit 0" "[ $? -eq 0 ]"
for i in 0 1 2; do
  "$simip" bench --scenes 6 --seed 5 --methods simip,random --shard-index $i --num-shards 3 \
    --out "$work/shard$i" --quiet --no-timing
done
"$simip" merge "$work/shard0" "$work/shard1" "$work/shard2" --out "$work/merged" --quiet
check "merged results.json identical" "cmp -s '$work/all/results.json' '$work/merged/results.json'"
check "results.md has Table III" "grep -q 'Success by plan length' '$work/all/results.md'"
check "report.html written" "[ -s '$work/all/report.html' ]"
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=3 "$simip" bench --scenes 6 --seed 5 \
  --methods simip,random --out "$work/slurm1" --quiet --no-timing
check "slurm env selects the shard" "diff -r '$work/shard1/runs' '$work/slurm1/runs' >/dev/null"

# A box's picture; other assets have none.
"$simip" describe box_b --picture "$work/box_b.png" >/dev/null
check "describe --picture writes a PNG" "[ -s '$work/box_b.png' ]"
"$simip" describe red_apple --picture "$work/apple.png" 2>"$work/err" >/dev/null
check "describe --picture of an apple exits 2" "[ $? -eq 2 ] && grep -q 'only a box' '$work/err'"

# A bench run re-run on its own: SCENE is the run's "scene" id, --seed its "seed".
seed3=$(sed -n 's/^ *"seed": \([0-9]*\),*$/\1/p' "$work/all/runs/00003_simip.json" | head -1)
"$simip" run random:5:3 --seed "$seed3" --out "$work/rerun3" --quiet --no-timing
check "bench scene id re-runs the bench run" "[ $? -eq 0 ] && [ -s '$work/rerun3/scene.json' ] && python3 -c '
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
sys.exit(0 if a[\"plan\"] == b[\"plan\"] and a[\"final_state\"] == b[\"final_state\"] else 1)' '$work/all/runs/00003_simip.json' '$work/rerun3/run.json'"
"$simip" run paper:x:3 --out "$work/badid" --quiet 2>"$work/err"
check "malformed bench scene id exits 2" "[ $? -eq 2 ] && grep -q 'SET:SEED:INDEX' '$work/err'"


# The judge: re-judging a run from its recorded final state agrees with the run.
"$simip" judge "$work/run1" > "$work/judge.txt"
check "judge agrees with run.json" "[ $? -eq 0 ] && grep -q 'executed success' '$work/judge.txt'"
python3 - "$work/run1/run.json" "$work/tampered" <<'PY'
import json, os, sys
r = json.load(open(sys.argv[1]))
# Drop the first object 30 cm up: the re-judged verdict must disagree with the recorded one.
o = r["final_state"][0]
o["X_WO"][2][3] += 0.3
o["lin_speed"] = 0.5
os.makedirs(sys.argv[2], exist_ok=True)
json.dump(r, open(sys.argv[2] + "/run.json", "w"))
PY
"$simip" judge "$work/tampered" > "$work/judge2.txt"
rc=$?
if grep -q '"executed_success": true' "$work/run1/run.json"; then
  check "judge sees a tampered final state" "[ $rc -eq 1 ] && grep -q 'disagrees' '$work/judge2.txt'"
fi
echo '{' > "$work/bad_run/run.json" 2>/dev/null || { mkdir -p "$work/bad_run"; echo '{' > "$work/bad_run/run.json"; }
"$simip" judge "$work/bad_run" 2>"$work/err" >/dev/null
check "judge of a malformed run.json exits 2" "[ $? -eq 2 ] && grep -q '^error: .*run.json' '$work/err'"

# Known failures: holds while the run fails that way, loud once it passes.
sed 's/"expect": {.*}/"expect": {"plan_status": "no_valid_action", "known_failure": "planning"}/' \
  "$src/scenes/plate_does_not_fit.json" > "$work/known.json"
"$simip" run "$work/known.json" --out "$work/known" --quiet --check-expect --no-timing
check "known failure that still fails passes" "[ $? -eq 0 ]"
sed 's/"expect": {.*}/"expect": {"plan_status": "solved", "known_failure": "physics"}/' \
  "$src/scenes/one_object.json" > "$work/fixed.json"
"$simip" run "$work/fixed.json" --out "$work/fixed" --quiet --check-expect --no-timing 2>"$work/err"
check "known failure that now passes fails loudly" "[ $? -eq 1 ] && grep -q 'now passes: remove known_failure' '$work/err'"

# Execution noise: seeded (same seed, same bytes), and bad values are exit 2.
for i in 1 2; do
  "$simip" run "$src/scenes/three_objects.json" --exec-noise 3,2 --out "$work/noise$i" --quiet --no-timing
done
check "noisy runs identical" "diff -r '$work/noise1' '$work/noise2' >/dev/null"
"$simip" run "$src/scenes/three_objects.json" --exec-noise 3,x --out "$work/x" 2>"$work/err" >/dev/null
check "bad --exec-noise exits 2" "[ $? -eq 2 ] && grep -q '^error: --exec-noise' '$work/err'"

# A folder holds one bench: resuming with another seed, or merging unrelated benches, is refused.
"$simip" bench --scenes 6 --seed 6 --methods simip,random --out "$work/all" --quiet --no-timing 2>"$work/err"
check "resume with another seed exits 2" "[ $? -eq 2 ] && grep -q 'other options' '$work/err'"
"$simip" bench --scenes 2 --seed 9 --methods simip --out "$work/other" --quiet --no-timing
"$simip" merge "$work/all" "$work/other" --out "$work/bad_merge" --quiet 2>"$work/err"
check "merging unrelated benches exits 2" "[ $? -eq 2 ] && grep -q 'hash' '$work/err'"
"$simip" merge "$work/shard0" "$work/shard0" --out "$work/dup_merge" --quiet 2>"$work/err"
check "merging a shard twice exits 2" "[ $? -eq 2 ] && grep -q 'overlapping shards' '$work/err'"

# A planner that crashes fails `run` (and `check`), so CI notices; the run's outputs are kept.
"$simip" run "$src/scenes/one_object.json" --planner-cmd "python3 -c 'import sys; sys.exit(3)'" \
  --out "$work/crash" --quiet 2>"$work/err"
check "a crashed planner fails run" "[ $? -eq 1 ] && grep -q '^error: the planner failed' '$work/err'"
check "a crashed planner's run is written" "grep -q '\"planner_error\"' '$work/crash/run.json'"
"$simip" check "$src/scenes/one_object.json" --planner-cmd "python3 -c 'import sys; sys.exit(3)'" \
  --out "$work/crash_check" >/dev/null 2>&1
check "a crashed planner fails check" "[ $? -eq 1 ]"

# Your own objects: a URDF imported, an asset checked, a scene that names its asset folder.
mkdir -p "$work/urdf"
cp "$src/assets/examples/bottle.ply" "$work/urdf/"
printf '<?xml version="1.0"?>\n<robot name="jar"><link name="body"><inertial><mass value="0.25"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial><visual><geometry><mesh filename="bottle.ply" scale="0.8 0.8 0.8"/></geometry></visual></link></robot>\n' > "$work/urdf/jar.urdf"
"$simip" assets import "$work/urdf/jar.urdf" --out "$work/mine" --class can >"$work/import.txt"
check "assets import exit 0" "[ $? -eq 0 ] && [ -s '$work/mine/jar.json' ] && grep -q 'mass 0.250 kg' '$work/import.txt'"
"$simip" render --random-scene --seed 3 --assets "$work/mine" --objects 'jar*2,red_apple' --out "$work/jars" --quiet
check "two jars in a random scene" "grep -q '\"jar_2\"' '$work/jars/labels.json'"
"$simip" assets check "$src/assets/examples/nope.json" 2>"$work/err" >/dev/null
check "assets check of a missing file exits 2" "[ $? -eq 2 ] && grep -q '^error: ' '$work/err'"
"$simip" check "$src/scenes/examples/apple_in_mug.json" --out "$work/mesh_check" >/dev/null
check "a scene brings its asset folder" "[ $? -eq 0 ]"

# One vocabulary: render's --randomize takes generate's kind names; the old flag is its alias.
"$simip" render "$src/scenes/one_object.json" --top-only --seed 5 --randomize lighting,table \
  --out "$work/rand_a" --quiet
"$simip" render "$src/scenes/one_object.json" --top-only --seed 5 --randomize-appearance \
  --out "$work/rand_b" --quiet
"$simip" render "$src/scenes/one_object.json" --top-only --seed 5 --out "$work/rand_c" --quiet
check "render --randomize lighting,table is --randomize-appearance" \
  "cmp -s '$work/rand_a/top/rgb.png' '$work/rand_b/top/rgb.png'"
check "render --randomize changes the look" \
  "! cmp -s '$work/rand_a/top/rgb.png' '$work/rand_c/top/rgb.png'"
"$simip" render "$src/scenes/one_object.json" --randomize camera --out "$work/rand_d" 2>"$work/err" >/dev/null
check "render --randomize camera: exit 2, says it is generate's" \
  "[ $? -eq 2 ] && grep -q \"^error: --randomize: 'camera' is generate's\" '$work/err'"
for c in render plan run check bench generate; do
  check "$c: --seed defaults to 0" "\"$simip\" $c --help | grep -q -- '--seed UINT=0 '"
done
for c in plan run check bench; do
  check "$c takes --models and --unknown-objects" \
    "\"$simip\" $c --help | grep -q -- '--models' && \"$simip\" $c --help | grep -q -- '--unknown-objects'"
done

finish
