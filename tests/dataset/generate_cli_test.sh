#!/usr/bin/env bash
# simip generate / merge / verify on the command line: exit 2 with `error: <flag>: …` for bad
# usage, 1 from verify when a file is corrupt, 0 otherwise.
set -uo pipefail
simip=$1 work=$2
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/../cli/check_lib.sh"
bad() {  # name, expected message regex, args…
  local name=$1 re=$2; shift 2
  "$simip" "$@" >/dev/null 2>"$work/err"
  local rc=$?
  check "$name exits 2 (got $rc)" "[ $rc -eq 2 ]"
  check "$name says '$re'" "grep -qE -- '^error: .*$re' '$work/err'"
}
small=(--scale 0.25 --captures-per-scene 2 --split train --quiet)

bad "no --scenes" "scenes" generate --out "$work/x"
bad "--scenes and --captures" "scenes|captures" generate --out "$work/x" --scenes 2 --captures 3
bad "--scenes 0" "scenes" generate --out "$work/x" --scenes 0
bad "--scenes abc" "scenes" generate --out "$work/x" --scenes abc
bad "no --out" "--out" generate --scenes 2
bad "--cameras side" "--cameras" generate --out "$work/x" --scenes 2 --cameras side
bad "--randomize sun" "--randomize" generate --out "$work/x" --scenes 2 --randomize lighting,sun
bad "--split twice" "--split" generate --out "$work/x" --scenes 2 --split train,train
bad "--split weight" "--split" generate --out "$work/x" --scenes 2 --split train:x,val
bad "--folds 1" "folds" generate --out "$work/x" --scenes 2 --folds 1
bad "--folds with --split" "folds|split" generate --out "$work/x" --scenes 2 --folds 5 --split a,b
bad "--shard-index >= --num-shards" "--shard-index" generate --out "$work/x" --scenes 2 --shard-index 2 --num-shards 2
bad "--jobs 0" "jobs" generate --out "$work/x" --scenes 2 --jobs 0
bad "--scale 9" "scale" generate --out "$work/x" --scenes 2 --scale 9
bad "--format bogus" "--format: unknown format .bogus." generate --out "$work/x" --scenes 2 --format bogus
bad "--format coco,bogus" "--format: unknown format .bogus." generate --out "$work/x" --scenes 2 --format coco,bogus
bad "--format ," "--format: no format" generate --out "$work/x" --scenes 2 --format ,
SLURM_ARRAY_TASK_ID=abc bad "bad SLURM_ARRAY_TASK_ID" "SLURM_ARRAY_TASK_ID" generate --out "$work/x" --scenes 2
bad "verify without manifest" "manifest.json" verify "$work/nowhere"

# A dataset, then the same folder with other arguments.
"$simip" generate --out "$work/ds" --scenes 2 --seed 2 "${small[@]}"
check "generate exit 0" "[ $? -eq 0 ]"
"$simip" generate --out "$work/ds_jobs" --scenes 2 --seed 2 --jobs 2 "${small[@]}"
check "--jobs 2 = --jobs 1" "diff -r '$work/ds' '$work/ds_jobs' >/dev/null"
bad "other args, same --out" "other arguments" generate --out "$work/ds" --scenes 2 --seed 3 "${small[@]}"
"$simip" verify "$work/ds" --quiet
check "verify clean exit 0" "[ $? -eq 0 ]"
check "no temporary files" "[ -z \"\$(find '$work/ds' -name '*.tmp.*')\" ]"

# Shards from the environment (Slurm array / Kubernetes indexed job), then merge.
for i in 0 1; do
  SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=2 "$simip" generate --out "$work/s$i" \
    --scenes 2 --seed 2 "${small[@]}"
done
"$simip" merge "$work/s0" "$work/s1" --out "$work/merged" --quiet
check "merge exit 0" "[ $? -eq 0 ]"
check "merged = single" "diff -r '$work/ds' '$work/merged' >/dev/null"
JOB_COMPLETION_INDEX=1 "$simip" generate --out "$work/k1" --num-shards 2 --scenes 2 --seed 2 "${small[@]}"
check "JOB_COMPLETION_INDEX picks shard 1" "diff -r '$work/s1' '$work/k1' >/dev/null"
bad "merge with a shard missing" "captures missing" merge "$work/s0" --out "$work/m0"
bad "merge of dataset shards without --out" "--out" merge "$work/s0" "$work/s1"
check "the default generate.json has no formats" "! grep -q formats '$work/ds/generate.json'"

# BOP output: shards in two folders merged, shards in one folder merged in place, and --jobs 2
# each equal one process byte for byte (bop/ and the manifest, which lists every BOP file).
bopargs=(--scenes 3 --seed 4 --cameras all --format coco,bop "${small[@]}")
same() {  # name, dir a, dir b
  check "$1: bop/ equal" "diff -r '$2/bop' '$3/bop' >/dev/null"
  check "$1: manifest.json equal" "cmp -s '$2/manifest.json' '$3/manifest.json'"
  check "$1: everything equal" "diff -r '$2' '$3' >/dev/null"
}
"$simip" generate --out "$work/bop" "${bopargs[@]}"
check "--format coco,bop exit 0" "[ $? -eq 0 ]"
check "bop/ has models, camera.json and scene files" \
  "ls '$work/bop'/bop/models/obj_000001.ply '$work/bop'/bop/camera.json '$work/bop'/bop/train/000002/scene_gt_info.json >/dev/null"
check "the manifest lists the BOP files" "grep -q 'bop/train/000001/mask_visib/000004_000000.png' '$work/bop/manifest.json'"
check "the manifest's command says --format coco,bop" "grep -q -- '--format coco,bop' '$work/bop/manifest.json'"
for i in 0 1; do
  "$simip" generate --out "$work/bop_s$i" --shard-index $i --num-shards 2 "${bopargs[@]}"
  "$simip" generate --out "$work/bop_shared" --shard-index $i --num-shards 2 "${bopargs[@]}"
done
"$simip" merge "$work/bop_s0" "$work/bop_s1" --out "$work/bop_merged" --quiet
check "BOP shards merged: exit 0" "[ $? -eq 0 ]"
same "BOP shards merged" "$work/bop" "$work/bop_merged"
# A BOP image's temporary file belongs to the shard of its scene (episode 1: shard 1), whatever
# its image id says.
tmp="$work/bop_shared/bop/train/000001/rgb/000004.png.tmp.99999"
: >"$tmp"
"$simip" generate --out "$work/bop_shared" --shard-index 0 --num-shards 2 "${bopargs[@]}"
check "shard 0 keeps shard 1's BOP temporary file" "[ -e '$tmp' ]"
"$simip" generate --out "$work/bop_shared" --shard-index 1 --num-shards 2 "${bopargs[@]}"
check "shard 1 removes its BOP temporary file" "[ ! -e '$tmp' ]"
"$simip" merge "$work/bop_shared" --out "$work/bop_shared" --quiet
same "BOP shards in one folder" "$work/bop" "$work/bop_shared"
"$simip" generate --out "$work/bop_jobs" --jobs 2 "${bopargs[@]}"
same "BOP --jobs 2" "$work/bop" "$work/bop_jobs"
cp -r "$work/bop_s1" "$work/bop_s1x"
sed -i 's/black_can/black_tin/' "$work/bop_s1x/bop/models/obj_names.json"
bad "merge of shards with other BOP models" "obj_names.json: the BOP models differ" \
  merge "$work/bop_s0" "$work/bop_s1x" --out "$work/m1"
sed -i 's/^    "bop"$/    "tiff"/' "$work/bop_s1x/generate.json"
bad "an unknown format in generate.json" "generate.json: formats: unknown format .tiff." \
  merge "$work/bop_s1x" --out "$work/m1"
# Resume and repair: a deleted BOP mask and model are made again, nothing else changes.
rm "$work/bop_jobs"/bop/train/000001/mask/000002_000001.png "$work/bop_jobs"/bop/models/obj_000003.ply
"$simip" verify "$work/bop_jobs" --quiet >/dev/null
check "verify misses a deleted BOP file (exit 1)" "[ $? -eq 1 ]"
"$simip" generate --out "$work/bop_jobs" "${bopargs[@]}" 2>"$work/err"
check "a deleted BOP mask: its capture is repaired" "grep -q '^repaired: 1 captures' '$work/err'"
same "BOP repaired" "$work/bop" "$work/bop_jobs"
"$simip" verify "$work/bop_jobs" --quiet
check "verify after the repair exit 0" "[ $? -eq 0 ]"
# --format bop alone: the same bop/ tree and no COCO files.
"$simip" generate --out "$work/bop_only" --scenes 3 --seed 4 --cameras all --format bop "${small[@]}"
check "--format bop: exit 0" "[ $? -eq 0 ]"
check "--format bop: bop/ as with coco,bop" "diff -r '$work/bop/bop' '$work/bop_only/bop' >/dev/null"
check "--format bop: no images/ nor annotations" \
  "[ ! -e '$work/bop_only/images' ] && [ ! -e '$work/bop_only/annotations.json' ] && [ ! -e '$work/bop_only/annotations' ]"
"$simip" verify "$work/bop_only"  >"$work/out"
check "--format bop: verify exit 0, nothing unlisted" "[ $? -eq 0 ] && grep -q ' 0 not in the manifest' '$work/out'"
bad "--format coco in a bop folder" "other arguments: .*formats" generate --out "$work/bop_only" --scenes 3 --seed 4 --cameras all "${small[@]}"

# The look: every kind, distractors and the geometry channels, in two shards merged and with
# --jobs 2, equal one process byte for byte; bad look flags are clear errors.
lookargs=(--scenes 2 --seed 6 --randomize all --channels normals,nocs --format coco,bop "${small[@]}")
"$simip" generate --out "$work/look" "${lookargs[@]}"
check "--randomize all --channels: exit 0" "[ $? -eq 0 ]"
check "the look is recorded per image" "grep -q '\"look\"' '$work/look/annotations.json'"
check "distractors are a category" "grep -q '\"name\":\"distractor\"' '$work/look/annotations.json'"
check "normals and NOCS are written" "ls '$work/look'/images/train/000000_normals.png '$work/look'/images/train/000000_nocs.png >/dev/null"
for i in 0 1; do
  "$simip" generate --out "$work/look_s$i" --shard-index $i --num-shards 2 "${lookargs[@]}"
done
"$simip" merge "$work/look_s0" "$work/look_s1" --out "$work/look_merged" --quiet
check "the look: merged shards = one process" "diff -r '$work/look' '$work/look_merged' >/dev/null"
"$simip" generate --out "$work/look_jobs" --jobs 2 "${lookargs[@]}"
check "the look: --jobs 2 = one process" "diff -r '$work/look' '$work/look_jobs' >/dev/null"
mkdir -p "$work/tex" && cp "$(ls "$work/look"/images/train/*_rgb.png | head -1)" "$work/tex/a.png"
"$simip" generate --out "$work/look_tex" --scenes 1 --randomize textures --textures "$work/tex" "${small[@]}"
check "--textures DIR: exit 0" "[ $? -eq 0 ]"
check "--textures DIR: the textures are DIR's" "grep -q '\"texture\":\"a.png\"' '$work/look_tex/annotations.json'"
bad "--shadows maybe" "--shadows" generate --out "$work/x" --scenes 2 --shadows maybe
bad "--channels depth2" "--channels: unknown .depth2." generate --out "$work/x" --scenes 2 --channels depth2
bad "--textures without a texture kind" "--textures" generate --out "$work/x" --scenes 2 --textures "$work/tex"
bad "--textures of a missing folder" "not a folder" generate --out "$work/x" --scenes 2 --randomize textures --textures "$work/none"
printf 'not an image' >"$work/tex/b.png"
bad "--textures with a broken image" "b.png.*not a readable image" generate --out "$work/x" --scenes 2 --randomize textures --textures "$work/tex"
scene="$(dirname "$0")/../../scenes/two_objects.json"
bad "render --randomize noise" "is generate.s" render "$scene" --out "$work/r" --randomize noise
bad "run --randomize distractors" "changes the scene" run "$scene" --out "$work/r" --randomize distractors
bad "run with a look and --view ipm" "--view: a look" run "$scene" --out "$work/r" --shadows on --view ipm
bad "bench --randomize camera" "is generate.s" bench --scenes 1 --out "$work/r" --randomize camera
# A closed loop in a look no training image had: held-out textures, shadows, other lights.
"$simip" run "$scene" --out "$work/run_look" --shadows on --randomize lighting,textures \
  --textures builtin:held-out --quiet
check "run in a held-out look: exit 0" "[ $? -eq 0 ]"
check "run in a held-out look: executed" "grep -q '\"executed_success\": true' '$work/run_look/run.json'"

# verify: a flipped byte is exit 1 and names the file.
f=$(ls "$work/ds"/images/*/000001_rgb.png | head -1)
printf '\x00' | dd of="$f" bs=1 seek=60 conv=notrunc status=none
"$simip" verify "$work/ds" >"$work/out" 2>&1
check "verify corrupt exits 1" "[ $? -eq 1 ]"
check "verify names the file" "grep -q '^corrupt: images/.*000001_rgb.png' '$work/out'"

# --scenes counts scenes (each --captures-per-scene captures), --captures counts captures; too
# few scenes for train/val/test is a warning, never a failure.
"$simip" generate --out "$work/five" --scenes 5 --seed 0 --scale 0.25 --captures-per-scene 2 --quiet 2>"$work/warn"
check "--scenes 5 with the default splits: exit 0" "[ $? -eq 0 ]"
check "--scenes 5: 10 captures" "[ \$(ls '$work/five'/fragments | wc -l) -eq 10 ]"
check "an empty split is a warning naming the scenes that fill every split" \
  "grep -q '^warning: split.* every split has one from --scenes [0-9]' '$work/warn'"
check "every split has its COCO file" "ls '$work/five'/annotations/{train,val,test}.json >/dev/null"
"$simip" generate --out "$work/seven" --captures 7 --seed 0 --scale 0.25 --captures-per-scene 2 --split train --quiet
check "--captures 7: 7 captures" "[ \$(ls '$work/seven'/fragments | wc -l) -eq 7 ]"
check "the manifest's command says --captures 7" "grep -q 'generate --captures 7 ' '$work/seven/manifest.json'"

finish
