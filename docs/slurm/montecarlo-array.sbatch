#!/usr/bin/env bash
# One shard of a Monte Carlo study per array task (docs/CLUSTER.md). Submitted by
# docs/slurm/submit.sh, which sets the study through the environment:
#   ASDPLAN (the binary), SCENARIO, STUDY (the study folder), SHARDS, and MC_ARGS (the
#   montecarlo flags every shard shares: --runs, --schemes, --seed, ...).
#SBATCH --job-name=asdplan-mc
#SBATCH --cpus-per-task=2
#SBATCH --output=%x-%A_%a.out
set -euo pipefail
i=${SLURM_ARRAY_TASK_ID:?run me as an array job: sbatch --array=0-N}
# Each shard in its own folder; a resubmitted task picks up where it stopped (--resume).
resume=()
[ -f "$STUDY/shard-$i/runs.jsonl" ] && resume=(--resume)
# shellcheck disable=SC2086  # MC_ARGS is a list of flags
"$ASDPLAN" montecarlo "$SCENARIO" $MC_ARGS --shard "$i/$SHARDS" \
    --out "$STUDY/shard-$i" --quiet "${resume[@]}"
