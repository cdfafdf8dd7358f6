#!/bin/bash
# A validation campaign as a Slurm job array: task i runs shard i+1 of N and
# writes its own result file; `smcplan merge` combines them afterwards.
#
#   sbatch --array=0-2 deploy/slurm/campaign.sbatch WORLD TRIALS SEED OUTDIR [OPTIONS...]
#
# The array's size is the shard count (SLURM_ARRAY_TASK_COUNT), so the same
# script runs any number of shards. OPTIONS are passed to `smcplan validate`
# unchanged (e.g. --noise 0.5 --mass-error 0.2). SMCPLAN may name the binary.
#SBATCH --job-name=smcplan-validate
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=smcplan-validate-%A_%a.out
set -euo pipefail
if [ $# -lt 4 ]; then
    echo "usage: sbatch --array=0-(N-1) $0 WORLD TRIALS SEED OUTDIR [validate options...]" >&2
    exit 2
fi
world=$1 trials=$2 seed=$3 outdir=$4
shift 4
: "${SLURM_ARRAY_TASK_ID:?run this script with sbatch --array=0-(N-1)}"
: "${SLURM_ARRAY_TASK_COUNT:?run this script with sbatch --array=0-(N-1)}"
shard="$((SLURM_ARRAY_TASK_ID + 1))/${SLURM_ARRAY_TASK_COUNT}"
mkdir -p "$outdir"
exec "${SMCPLAN:-smcplan}" validate "$world" --trials "$trials" --seed "$seed" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard "$shard" --json \
    --out "$outdir/shard-${SLURM_ARRAY_TASK_ID}.json" "$@"
