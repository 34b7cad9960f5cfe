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
# shellcheck disable=SC2206 # MRID_BATCH_FLAGS is a list of words
flags=(${MRID_BATCH_FLAGS:-})
# As many fit threads as CPUs allocated: by itself mrid starts one per core
# of the node (its CPU affinity is not looked at), too many in a 1-CPU task.
[[ " ${MRID_BATCH_FLAGS:-} " == *" --threads"* ]] || flags+=(--threads "${SLURM_CPUS_PER_TASK:-1}")
# Exit 6 (the campaign failed) is kept: Slurm then marks the task FAILED.
exec "$MRID" batch "$ROOT" -o "$OUT" --index "$SLURM_ARRAY_TASK_ID" --jobs 1 "${flags[@]}"
