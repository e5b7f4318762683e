#!/bin/bash
# One clshade batch split over a Slurm job array: each array task runs one shard of the
# jobs, with no coordination beyond the shared output folder, and writes its own manifest
# OUTDIR/manifest-I-of-N.jsonl.
#
#   sbatch --array=0-15 bench/slurm_array.sh JOBS.json OUTDIR
#   clshade batch JOBS.json -o OUTDIR --status      # when the array is done; 0: complete
#
# `--shard slurm` takes the shard from Slurm's own numbers: I = (TASK_ID - TASK_MIN) /
# TASK_STEP, N = TASK_COUNT, so --array=0-15, 1-16 and 0-30:2 all make 16 shards. A list
# that is not evenly spaced (--array=1,5,9) is refused by every task, with the values.
# A task that failed or was preempted resumes where it stopped when it is requeued
# (`scontrol requeue JOBID_TASK`) or when the same array is submitted again (its tasks
# skip the jobs already done); its log keeps every run (--open-mode=append). README,
# "Batches on a Slurm cluster".
#SBATCH --job-name=clshade-batch
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=clshade-batch-%A_%a.log
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

JOBS=${1:?usage: sbatch --array=A-B[:S] bench/slurm_array.sh JOBS.json OUTDIR}
OUT=${2:?usage: sbatch --array=A-B[:S] bench/slurm_array.sh JOBS.json OUTDIR}

# Slurm sends SIGTERM before it kills a task at its time limit, on preemption or on
# requeue: clshade stops after the current job with its manifest consistent (exit 130).
exec "${CLSHADE:-clshade}" batch "$JOBS" -o "$OUT" --shard slurm --progress log
