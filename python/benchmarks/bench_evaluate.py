"""Throughput of `Scenario.evaluate` from Python against `asdplan bench` (a benchmark, not a
test: the machines are shared and noisy, so it prints a ratio measured in one run).

    python python/benchmarks/bench_evaluate.py [--scenario FILE] [--pop 2000] [--reps 5]
        [--backend cpu]

Alternates the two (CLI, Python, CLI, Python, ...) on the same random population size and
prints each one's median paths/s and the ratio Python / CLI. The issue's bar: >= 80 %.
"""

import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

import asdplan

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("ASDPLAN_BIN", str(ROOT / "target" / "release" / "asdplan"))


def cli_paths_per_s(scenario, pop, reps, backend):
    out = subprocess.run(
        [BIN, "bench", "--backend", backend, "--pop", str(pop), "--reps", str(reps),
         "--scenario", str(scenario), "--json"],
        capture_output=True, text=True, check=True,
    ).stdout
    return json.loads(out)["results"][0]["paths_per_s"]


def python_paths_per_s(s, pop, reps, backend, seed):
    # Random ASD genes within their bounds, as `asdplan bench` draws them.
    rng = np.random.default_rng(seed)
    b = s.gene_bounds("asd")
    genes = b[:, 0] + (b[:, 1] - b[:, 0]) * rng.random((pop, b.shape[0]))
    s.evaluate_genes(genes, backend=backend)  # the evaluator made once, warm
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        s.evaluate_genes(genes, backend=backend)
        times.append(time.perf_counter() - t)
    return pop / statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper-fixed.toml"))
    ap.add_argument("--pop", type=int, default=2000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    s = asdplan.Scenario.from_file(a.scenario)
    cli, py = [], []
    for k in range(a.rounds):
        cli.append(cli_paths_per_s(a.scenario, a.pop, a.reps, a.backend))
        py.append(python_paths_per_s(s, a.pop, a.reps, a.backend, k))
    c, p = statistics.median(cli), statistics.median(py)
    print(f"{s.name}, population {a.pop}, backend {a.backend}, {a.rounds} alternated rounds")
    print(f"asdplan bench: {c:,.0f} paths/s  (rounds: {', '.join(f'{x:,.0f}' for x in cli)})")
    print(f"Python evaluate: {p:,.0f} paths/s  (rounds: {', '.join(f'{x:,.0f}' for x in py)})")
    print(f"Python / CLI: {100.0 * p / c:.1f} %")


if __name__ == "__main__":
    main()
