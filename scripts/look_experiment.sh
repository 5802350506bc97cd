#!/usr/bin/env bash
# The experiment of docs/datasets.md ("Does the look matter?"): the detector and the segmenter
# trained on the flat look and on the randomised look (the same number of images), evaluated
# on a clean test split and on a held-out appearance domain (shadows on, lights drawn anew,
# procedural textures no training image used, distractors).
#
#   scripts/look_experiment.sh [OUT]     (default out/look_experiment; about 40 min on 2 cores)
#
# BUILD (default build) is the build folder; N (default 600) the training captures per look.
# The last step prints the table (scripts/look_table.py).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
OUT=${1:-out/look_experiment}
N=${N:-600}
S="$BUILD/simip"
mkdir -p "$OUT"
look=lighting,table,noise,distractors,textures,materials,shadows,background,blur,exposure,jpeg
run() { echo "\$ $*"; "$@"; }
run "$S" generate --out "$OUT/train_flat" --captures "$N" --seed 41 --split train --jobs 2 --quiet
run "$S" generate --out "$OUT/train_look" --captures "$N" --seed 41 --split train --jobs 2 \
  --randomize "$look" --quiet
run "$S" generate --out "$OUT/test_clean" --captures 120 --seed 43 --split test --jobs 2 --quiet
run "$S" generate --out "$OUT/test_shifted" --captures 120 --seed 43 --split test --jobs 2 \
  --shadows on --randomize lighting,textures,distractors --textures builtin:held-out --quiet
for m in flat look; do
  mkdir -p "$OUT/models_$m"
  # The box segmenter and the completion networks are the shipped ones (not part of the
  # experiment; the closed loop below needs them).
  cp models/learned/box_segmenter.pt models/learned/completion_*.pt "$OUT/models_$m/"
  run "$S" train detector --data "$OUT/train_$m" --out "$OUT/models_$m/detector.pt" \
    --epochs 8 --seed 1 --threads 2 --quiet
  run "$S" train segmenter --data "$OUT/train_$m" --out "$OUT/models_$m/segmenter.pt" \
    --epochs 4 --seed 1 --threads 2 --quiet
  for t in clean shifted; do
    run "$S" eval --data "$OUT/test_$t" --models "$OUT/models_$m" --split test \
      --timed-images 0 --out "$OUT/eval_${m}_on_$t" --quiet
  done
done
run python3 scripts/look_table.py "$OUT"
# Each network set in the closed loop on 40 paper scenes rendered in the shifted look.
for m in flat look; do
  run "$S" bench --perception learned --models "$OUT/models_$m" --scene-set paper --scenes 40 \
    --seed 1 --methods simip --jobs 2 --shadows on --randomize lighting,textures \
    --textures builtin:held-out --out "$OUT/bench_${m}_shifted" --quiet
done
