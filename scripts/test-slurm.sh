#!/usr/bin/env bash
# CI test of docs/CLUSTER.md: a Monte Carlo study submitted to a real single-node Slurm as
# a job array of shards with a dependent merge job (docs/slurm/submit.sh), against the same
# study run in one process. The merged summary must equal the one-process summary in every
# column but the wall times. Skipped, loudly, only where Slurm cannot start (no root, no
# slurm-wlm); ASDPLAN_REQUIRE_SLURM=1 makes that a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${ASDPLAN_BIN:-target/release/asdplan}")

skip() {
    if [ "${ASDPLAN_REQUIRE_SLURM:-0}" = 1 ]; then
        echo "test-slurm: FAILED: $1 (ASDPLAN_REQUIRE_SLURM=1)" >&2
        exit 1
    fi
    echo "*** SLURM COULD NOT START ($1): the cluster test is SKIPPED ***" >&2
    exit 0
}
command -v sbatch >/dev/null || skip "no sbatch on PATH (Debian: apt-get install slurm-wlm munge)"
[ "$(id -u)" = 0 ] || skip "starting slurmctld and slurmd here needs root"
# The daemons this test starts are stopped when it ends, however it ends; ones already
# running before it (a cluster of the user's) are left alone.
already=" "
for d in munged slurmctld slurmd; do
    if pgrep -x "$d" >/dev/null; then already="$already$d "; fi
done
stop_started() {
    local stopped=()
    for d in slurmd slurmctld munged; do
        case "$already" in
        *" $d "*) ;;
        *) pkill -x "$d" 2>/dev/null && stopped+=("$d") ;;
        esac
    done
    # Until they are gone (a few seconds at most), so that nothing outlives the test.
    for d in "${stopped[@]}"; do
        for _ in $(seq 20); do
            pgrep -x "$d" >/dev/null || break
            sleep 0.5
        done
    done
}
trap stop_started EXIT
scripts/slurm-local.sh || skip "scripts/slurm-local.sh failed"

work=$(mktemp -d)
trap 'rm -rf "$work"; stop_started' EXIT
scenario=scenarios/paper-open.toml
args=(--runs 4 --schemes fs,asd --pop 30 --iters 20 --no-baseline --backend cpu --seed 7)

merge=$(ASDPLAN="$bin" docs/slurm/submit.sh "$scenario" "$work/study" 3 "${args[@]}")
echo "test-slurm: submitted 3 shards and merge job $merge"
for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$merge" 2>/dev/null)" ] && break
    sleep 1
done
if [ ! -f "$work/study/merged/summary.csv" ]; then
    echo "test-slurm: FAILED: no merged summary; the jobs' logs:" >&2
    tail -n 20 "$work"/study/logs/*.out >&2 || true
    exit 1
fi
"$bin" montecarlo "$scenario" "${args[@]}" --out "$work/one" --quiet >/dev/null
for s in 0 1 2; do
    [ -s "$work/study/shard-$s/runs.jsonl" ] || { echo "test-slurm: FAILED: shard $s ran nothing" >&2; exit 1; }
done
python3 - "$work/one/summary.csv" "$work/study/merged/summary.csv" <<'PY'
import csv, sys
one, merged = (list(csv.DictReader(open(p))) for p in sys.argv[1:3])
wall = {"time_mean_s", "time_std_s"}
strip = lambda rows: [{k: v for k, v in r.items() if k not in wall} for r in rows]
if strip(one) != strip(merged):
    sys.exit(f"test-slurm: FAILED: the merged summary differs from the one-process one:\n{one}\n{merged}")
print(f"test-slurm: the merged summary of 3 Slurm shards equals the one-process study ({len(one)} rows)")
PY
