#!/usr/bin/env bash
# Slurm array job: one campaign per array task, same code as `mrid batch`.
#
#   1. Count the campaigns and set the array range to 0..COUNT-1:
#        mrid batch ROOT -o OUT --list | wc -l
#   2. Submit (ROOT, OUT and MRID taken from the environment):
#        ROOT=/data/bench OUT=/data/fits MRID=$PWD/build/src/mrid \
#          sbatch --array=0-$((COUNT-1)) scripts/slurm-refit.sbatch
#   3. Merge once the array has finished: a plain run skips every campaign a
#      task completed, refits any that failed or were cut off, and writes the
#      merged summary and OUT/batch.json:
#        sbatch --dependency=afterany:<array job id> --wrap "$MRID batch $ROOT -o $OUT"
#      (or run `mrid batch ROOT -o OUT` by hand).
# Tasks never write OUT/batch.json themselves, so they cannot race on it;
# each writes only OUT/<its campaign>/ (atomically, stamp last).
#SBATCH --job-name=mrid-refit
#SBATCH --array=0-99
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:15:00
#SBATCH --output=mrid-refit-%A_%a.log
set -euo pipefail
: "${ROOT:?set ROOT to the archive folder}" "${OUT:?set OUT to the output root}"
MRID=${MRID:-mrid}
# Exit 6 (the campaign failed) is kept: Slurm then marks the task FAILED.
exec "$MRID" batch "$ROOT" -o "$OUT" --index "$SLURM_ARRAY_TASK_ID" --jobs 1 ${MRID_BATCH_FLAGS:-}
