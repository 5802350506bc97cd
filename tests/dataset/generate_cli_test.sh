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
