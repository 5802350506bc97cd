#!/bin/bash
# Joins the shards generate.sbatch wrote into $OUT (annotations.json, manifest.json) and
# checks every file against the manifest. Submit with --dependency=afterok:<array job id>.
#SBATCH --job-name=simip-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
set -euo pipefail
: "${OUT:?set OUT to the dataset directory}"
"${SIMIP:-simip}" merge "$OUT" --out "$OUT" --quiet
exec "${SIMIP:-simip}" verify "$OUT" --quiet
