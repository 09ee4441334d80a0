#!/usr/bin/env bash
# A sweep on a Slurm cluster: a job array runs the shards, a job that waits for all of them
# merges the summary.
#
#   bash docs/cluster/slurm_sweep.sh SWEEP_FILE OUT_DIR [SHARDS]
#
# Each array task runs shard SLURM_ARRAY_TASK_ID of SLURM_ARRAY_TASK_COUNT (fuzzy-swarm reads
# both; --array=1-N works as 0-(N-1) through SLURM_ARRAY_TASK_MIN), its cells in parallel over
# the task's CPUs. A task that is requeued or rerun skips the cells it already finished.
# OUT_DIR must be on a file system every node sees. `fuzzy-swarm` must be on the nodes' PATH
# (cargo install --path . on a shared prefix, or a container).
set -euo pipefail
sweep=${1:?sweep file}
out=${2:?output folder}
shards=${3:-16}

array=$(sbatch --parsable \
    --job-name=fuzzy-sweep \
    --array="0-$((shards - 1))" \
    --cpus-per-task=4 \
    --time=02:00:00 \
    --output="$out/slurm-%A_%a.log" \
    --wrap "fuzzy-swarm sweep '$sweep' --out '$out' --jobs \$SLURM_CPUS_PER_TASK --quiet")

sbatch --job-name=fuzzy-sweep-merge \
    --dependency="afterok:$array" \
    --output="$out/slurm-merge-%j.log" \
    --wrap "fuzzy-swarm merge '$out'"

echo "submitted shards as job $array; the merge runs when all of them have finished"
