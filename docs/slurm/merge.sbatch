#!/usr/bin/env bash
# The study's summary from every shard (docs/CLUSTER.md): runs after the whole array
# (submit.sh makes it depend on it with afterok).
#SBATCH --job-name=asdplan-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=%x-%j.out
set -euo pipefail
shards=()
for ((i = 0; i < SHARDS; i++)); do shards+=("$STUDY/shard-$i"); done
"$ASDPLAN" montecarlo-merge --out "$STUDY/merged" "${shards[@]}"
