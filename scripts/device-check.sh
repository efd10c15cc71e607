#!/usr/bin/env bash
# The GPU check, prepared to run in one device call of at most 10 minutes (issues #4 and
# #36, see docs/PERFORMANCE.md): the GPU tests on the real adapter (the differential test of
# shader, port and reference on every layout among them), `asdplan bench` on CPU and GPU
# from 2,000 to 1,000,000 paths with both kernels (`--tile-walk`: a workgroup per path beside
# an invocation per path), the same on the double gyre, the level set on both backends, then
# GA and QPSO plans of 1,000,000 paths. Build here first
# (`scripts/device-check.sh --prepare`), then on the device machine run it with `.gl` and
# `device-bin` carried:
#   for f in .gl/*.deb; do dpkg -x $f /; done; ldconfig; scripts/device-check.sh
set -uo pipefail
cd "$(dirname "$0")/.."

if [ "${1:-}" = "--prepare" ]; then
    set -e
    cargo build --release
    mkdir -p device-bin
    cp target/release/asdplan device-bin/
    # The GPU test binary (its name carries a hash).
    exe=$(cargo test --release --test gpu --no-run --message-format=json 2>/dev/null |
        python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "gpu" and m.get("executable"):
        print(m["executable"])')
    cp "$exe" device-bin/gpu-tests
    # The carried tree is limited to 64 MiB: drop the line tables.
    strip device-bin/asdplan device-bin/gpu-tests
    ls -l device-bin
    exit 0
fi

out=${OUT:-/tmp/device-out}
# ASDPLAN_POPS shortens the list for a dry run here (lavapipe would take hours at 1,000,000).
pops=${ASDPLAN_POPS:-200,2000,20000,200000,1000000}
mkdir -p "$out"
if ! ldconfig -p | grep -q libvulkan; then
    echo "no Vulkan loader: unpack .gl/*.deb first (device README)" >&2
fi
nvidia-smi --query-gpu=name,driver_version,clocks.max.sm --format=csv 2>&1 | tee "$out/gpu.txt"
./device-bin/asdplan devices 2>&1 | tee "$out/devices.txt"
# Parity on the real adapter: a missing adapter fails instead of skipping.
ASDPLAN_REQUIRE_GPU=1 ASDPLAN_ROOT="$PWD" ASDPLAN_BIN="$PWD/device-bin/asdplan" ./device-bin/gpu-tests --test-threads 1 2>&1 |
    tail -n 30 | tee "$out/gpu-tests.txt"
./device-bin/asdplan bench --backend cpu,gpu --pop "$pops" --reps 3 \
    2>&1 | tee "$out/bench.txt"
./device-bin/asdplan bench --backend gpu --tile-walk --pop "$pops" --reps 3 --json \
    >"$out/bench.json" 2>"$out/bench-json.err"
# A time-varying forecast: the per-path walk and the tiled walk, every generation windowed.
./device-bin/asdplan bench --backend cpu,gpu --tile-walk --pop "$pops" --reps 3 \
    --scenario scenarios/double-gyre.toml 2>&1 | tee "$out/bench-gyre.txt"
# The level set's T* on both backends (MODEL.md §18).
./device-bin/asdplan bench --algo levelset --backend cpu,gpu --scenario scenarios/paper-fixed.toml \
    2>&1 | tee "$out/bench-levelset.txt"
# The whole planner at a million paths on the GPU: how the optimizer's host loop compares
# with the device's generations (docs/PERFORMANCE.md, "The planner's own loop").
plan_pop=${ASDPLAN_PLAN_POP:-1000000}
for algo in ga qpso; do
    { time ./device-bin/asdplan plan scenarios/paper-open.toml --preset paper --algo "$algo" --pop "$plan_pop" \
        --iters 3 --backend gpu --no-gap --out "$out/plan-$algo"; } 2>&1 | tee "$out/plan-$algo.txt"
done
# The default plan on the GPU: the auto preset's larger budget (ten times the CPU's).
{ time ./device-bin/asdplan plan scenarios/paper-fixed.toml --backend gpu --out "$out/plan-auto"; } \
    2>&1 | tee "$out/plan-auto.txt"
