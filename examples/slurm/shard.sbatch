#!/bin/bash
# One shard of a havsim batch per array task. Submit with submit.sh (it sets N and the merge);
# by hand: sbatch --array=0-7 shard.sbatch  (N = 8 shards, K = 0 .. 7).
#SBATCH --job-name=havsim-shard
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=havsim-shard-%A_%a.log
set -euo pipefail
: "${SCENARIO:=examples/fleet/fleet.toml}"
: "${PARTS:=parts}"
# K counts from 0 like SLURM_ARRAY_TASK_ID; N is the array's size.
havsim batch "$SCENARIO" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --out "$PARTS/$SLURM_ARRAY_TASK_ID" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}"
