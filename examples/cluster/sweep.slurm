#!/usr/bin/env bash
# A sweep split over a Slurm job array: task I of N runs `--shard I/N`, a last job merges.
#   sbatch --array=1-8 examples/cluster/sweep.slurm assets/sweeps/thousand.toml
#   sbatch --dependency=afterok:<array job id> --wrap \
#     "honker sweep merge out/shards/* --out out/sweep"
#SBATCH --job-name=honker-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=00:30:00
#SBATCH --output=out/slurm-%A_%a.log
set -euo pipefail
SWEEP="${1:?usage: sbatch --array=1-N sweep.slurm SWEEP.toml}"
N="${SLURM_ARRAY_TASK_COUNT:?run as a job array}"
I="${SLURM_ARRAY_TASK_ID:?run as a job array}"
honker sweep "$SWEEP" --shard "$I/$N" --threads "${SLURM_CPUS_PER_TASK:-2}" --out "out/shards/$I"
