#!/bin/bash
# One clshade batch split over a Slurm job array: each array task runs every N-th job
# (`--shard I/N`), with no coordination beyond the shared output folder, and writes its
# own manifest OUTDIR/manifest-I-of-N.jsonl.
#
#   sbatch --array=0-15 bench/slurm_array.sh JOBS.json OUTDIR
#
# A task that fails or is preempted is rerun as is (`sbatch --array=7 ...`): it skips
# the jobs it already finished. Merge the manifests when all tasks are done:
#
#   cat OUTDIR/manifest-*-of-16.jsonl > OUTDIR/manifest.jsonl
#   jq -s '[length, (map(.job) | unique | length), (map(select(.status != "done")) | length)]' \
#       OUTDIR/manifest.jsonl
#
# ([rows, distinct jobs, jobs not done]: a complete batch of M jobs prints [M, M, 0]). The merged manifest.jsonl is also what an
# unsharded `clshade batch JOBS.json -o OUTDIR` resumes from.
#SBATCH --job-name=clshade-batch
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=clshade-batch-%A_%a.log
#SBATCH --requeue
set -euo pipefail

JOBS=${1:?usage: sbatch --array=0-N bench/slurm_array.sh JOBS.json OUTDIR}
OUT=${2:?usage: sbatch --array=0-N bench/slurm_array.sh JOBS.json OUTDIR}
CLSHADE=${CLSHADE:-clshade}

# Array indices may start anywhere (--array=1-16): shards count from the first one.
INDEX=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
COUNT=${SLURM_ARRAY_TASK_COUNT:?run this script as a Slurm array job (sbatch --array=...)}

# Slurm sends SIGTERM before it kills a task at its time limit or on preemption:
# clshade stops after the current job with its manifest consistent (exit 130).
exec "$CLSHADE" batch "$JOBS" -o "$OUT" --shard "$INDEX/$COUNT" --progress log
