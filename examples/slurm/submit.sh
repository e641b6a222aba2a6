#!/bin/bash
# Submits N shards of a scenario as a Slurm job array, then its merge, which starts only when
# every shard succeeded. Run from the folder the scenario's paths are relative to:
#   N=8 SCENARIO=examples/fleet/fleet.toml PARTS=parts OUT=results/fleet examples/slurm/submit.sh
set -euo pipefail
here=$(dirname "$0")
: "${N:=8}"
export SCENARIO="${SCENARIO:-examples/fleet/fleet.toml}"
export PARTS="${PARTS:-parts}"
export OUT="${OUT:-results/fleet}"
# --array on the command line overrides the script's #SBATCH --array: tasks K = 0 .. N-1
jobid=$(sbatch --parsable --array="0-$((N - 1))" "$here/shard.sbatch")
jobid=${jobid%%;*}   # --parsable prints JOBID or JOBID;CLUSTER
sbatch --parsable --dependency="afterok:$jobid" "$here/merge.sbatch"
echo "submitted: shards $jobid (array 0-$((N - 1))), merge after them"
