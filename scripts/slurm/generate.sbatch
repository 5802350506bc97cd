#!/bin/bash
# One shard of `simip generate` per array task; every task writes into the same $OUT (a
# shared file system), then merge.sbatch joins them. The array must be 0…K−1: the shard
# index and count come from SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT.
#
#   export OUT=/shared/datasets/ds1 SCENES=2000 SEED=1   # scenes of 6 captures
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm/generate.sbatch --cameras all)
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch
#
# A failed or pre-empted task is simply resubmitted (`sbatch --array=<i> …`): it resumes.
#SBATCH --job-name=simip-generate
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --time=04:00:00
#SBATCH --requeue
set -euo pipefail
: "${OUT:?set OUT to the dataset directory}" "${SCENES:?set SCENES to the number of scenes}"
exec "${SIMIP:-simip}" generate --out "$OUT" --scenes "$SCENES" --seed "${SEED:-0}" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "$@"
