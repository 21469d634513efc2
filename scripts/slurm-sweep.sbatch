#!/bin/bash
# One shard of a sweep per task of a Slurm job array (docs/sweep.md, "Clusters: shards and Slurm").
#
#   mkdir -p logs
#   sbatch [--array=0-7] scripts/slurm-sweep.sbatch PRESET SHARDS_DIR [more sweep flags]
#
# Task K of an array of N tasks (--array=0-(N-1)) runs
#   softswitch sweep PRESET --shard K/N --threads <cpus per task> --out SHARDS_DIR/K --resume
# from the folder sbatch was called in. SOFTSWITCH names the binary (default
# target/release/softswitch). The #SBATCH lines are defaults; options given to sbatch win.
# scripts/slurm-test.sh runs this file on a single-node cluster.
#SBATCH --job-name=softswitch-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=logs/sweep-%A_%a.log
set -euo pipefail
usage="usage: sbatch --array=0-(N-1) scripts/slurm-sweep.sbatch PRESET SHARDS_DIR [sweep flags]"
preset=${1:?$usage}
shards=${2:?$usage}
shift 2
K=${SLURM_ARRAY_TASK_ID:?not an array task: $usage}
N=$((SLURM_ARRAY_TASK_MAX + 1))
if [ "${SLURM_ARRAY_TASK_MIN}" != 0 ] || [ "${SLURM_ARRAY_TASK_COUNT:-$N}" != "$N" ]; then
  echo "the array must be 0-(N-1) without gaps, got ${SLURM_ARRAY_TASK_MIN}-${SLURM_ARRAY_TASK_MAX} (${SLURM_ARRAY_TASK_COUNT:-?} tasks)" >&2
  exit 2
fi
# --threads only when Slurm says how many CPUs a task has (otherwise every core)
threads=()
if [ -n "${SLURM_CPUS_PER_TASK:-}" ]; then threads=(--threads "$SLURM_CPUS_PER_TASK"); fi
srun "${SOFTSWITCH:-target/release/softswitch}" sweep "$preset" \
  --shard "$K/$N" "${threads[@]}" --out "$shards/$K" --resume "$@"
