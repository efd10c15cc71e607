#!/usr/bin/env bash
# Submits a Monte Carlo study as a Slurm job array of SHARDS tasks and a merge job that
# runs when all of them have succeeded (docs/CLUSTER.md):
#
#   docs/slurm/submit.sh SCENARIO STUDY_DIR SHARDS [montecarlo flags...]
#   docs/slurm/submit.sh scenarios/paper-moving.toml /scratch/$USER/mc 16 --runs 100
#
# Prints the merge job's id (sbatch --parsable), so a caller can wait on it. Extra sbatch
# options (a partition, an account, a time limit) go in SBATCH_* variables, which sbatch
# reads itself (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT).
set -euo pipefail
if [ $# -lt 3 ]; then
    sed -n '2,11p' "$0" >&2
    exit 2
fi
scenario=$(realpath "$1")
study=$(realpath -m "$2")
shards=$3
shift 3
here=$(dirname "$(realpath "$0")")
asdplan=${ASDPLAN:-$(command -v asdplan || realpath "$here/../../target/release/asdplan")}
mkdir -p "$study/logs"
export ASDPLAN="$asdplan" SCENARIO="$scenario" STUDY="$study" SHARDS="$shards" MC_ARGS="$*"
array=$(sbatch --parsable --array="0-$((shards - 1))" --chdir="$study/logs" \
    --export=ALL "$here/montecarlo-array.sbatch")
sbatch --parsable --dependency="afterok:${array%%;*}" --chdir="$study/logs" \
    --export=ALL "$here/merge.sbatch"
