#!/bin/bash
# The merge of every shard's partial into the batch's outputs; submit.sh runs it after the
# whole array succeeded (--dependency=afterok:ARRAY_JOB_ID).
#SBATCH --job-name=havsim-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=havsim-merge-%j.log
set -euo pipefail
: "${PARTS:=parts}"
: "${OUT:=results/fleet}"
havsim merge "$PARTS"/* --out "$OUT"
