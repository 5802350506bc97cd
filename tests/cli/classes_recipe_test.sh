#!/usr/bin/env bash
# Classes are data, end to end (docs/assets.md's recipe): a mesh asset of a class of its own
# ("mug") → generate → train the three networks → eval and plan with them. Tiny on purpose:
# it checks that the class travels through every step, not how well one epoch learns it.
set -uo pipefail
simip=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work/assets" "$work/models"
source "$(dirname "$0")/check_lib.sh"
export SIMIP_CACHE="$work/cache"
cd "$work" || exit 1
cp "$src/assets/examples/mug.obj" "$src/assets/examples/mug.mtl" assets/
sed -e 's/"name": "mug"/"name": "teal_mug"/' -e 's/"class": "cup"/"class": "mug"/' \
  "$src/assets/examples/mug.json" > assets/teal_mug.json

"$simip" generate --out ds --assets assets --objects "teal_mug*2,red_apple,black_can" \
  --captures 8 --captures-per-scene 2 --split train --seed 3 --quiet > gen.txt 2>&1
check "generate: exit 0" "[ $? -eq 0 ]"
check "COCO categories: mug after the built-in seven, annotated" "python3 - <<'PY'
import json
a = json.load(open('ds/annotations.json'))
cats = {c['name']: c['id'] for c in a['categories']}
assert cats.get('mug') == 8 and cats['box'] == 7, cats
assert sum(x['category_id'] == 8 for x in a['annotations']) == 16
assert json.load(open('ds/generate.json'))['classes'][-1] == 'mug'
PY"

for n in detector segmenter box-segmenter; do
  "$simip" train "$n" --data ds --split train --out "models/${n/-/_}.pt" --epochs 1 --batch 2 \
    --threads 2 > "train_$n.txt" 2>&1
  check "train $n: exit 0" "[ $? -eq 0 ]"
  check "train $n: the weights hold the class list with mug" \
    "grep -q '^classes (in the weights): can, cup, plate, bowl, apple, cuboid, box, mug$' train_$n.txt"
done

# (An eval with these one-epoch weights would segment a hundred weak detections per image.)
"$simip" eval --data ds --split train --out ev_shipped --quiet --unknown-objects on > ev_sh.txt 2>&1
check "eval with the shipped weights: exit 0" "[ $? -eq 0 ]"
check "the shipped weights do not know mug, say so, and report some mugs as unknown" "python3 -c \"
import json; m = json.load(open('ev_shipped/metrics.json'))
assert 'mug' not in m['weights_classes'], m['weights_classes']
assert m['objects_of_classes_unknown_to_the_weights'] == {'mug': 16}, m
assert m['objects_reported_unknown'] >= 1, m\""

cat > scene.json <<'JSON'
{"format": "simip-scene/1", "assets": ["assets"],
 "box": {"asset": "box_a", "x": -0.25, "y": 0.0, "yaw_deg": 0},
 "objects": [{"name": "left_mug", "asset": "teal_mug", "x": 0.12, "y": -0.1},
             {"name": "right_mug", "asset": "teal_mug", "x": 0.15, "y": 0.12}]}
JSON
# The completion networks know no classes: the shipped ones serve any dataset.
cp "$src/models/learned/completion_mask.pt" "$src/models/learned/completion_content.pt" models/
"$simip" plan scene.json --perception learned --models models --out plan > plan.txt 2>&1
check "plan with the trained weights: exit 0" "[ $? -eq 0 ]"
check "plan.json written" "[ -s plan/plan.json ]"
"$simip" plan scene.json --perception oracle --out plan_oracle > plan_oracle.txt 2>&1
check "the oracle's plan moves both mugs, of class mug" "python3 -c \"
import json; p = json.load(open('plan_oracle/plan.json'))
assert p['status'] == 'solved', p['status']
assert sorted((s['object'], s['class']) for s in p['steps']) == [('left_mug', 'mug'), ('right_mug', 'mug')], p['steps']\""
finish
