#!/usr/bin/env python3
"""Extra rows for the paper's Monte Carlo table (docs/REPRODUCTION.md, Tables I-II): the
budgeted search (`plan --preset auto --init random --budget B`, no baseline seeds) for each
optimizer and scheme, over seeds 0..N-1, at the evaluations one paper run spends (20,200).

    python3 benches/study_rows.py [--runs 100] [--budget 20200] [--scenario paper-open]
        [--out study-rows.jsonl]

Each run is one `asdplan plan ... --json --no-baseline --backend cpu --quiet`; results are
appended to --out as JSON lines (a rerun skips those already there). Prints Markdown rows:
best mean and std (s), evaluations, wall time per run (mean and std), and the gap of the
mean to the graph baseline's refined path (`plan --algo graph`).
"""
import argparse
import os
import statistics

from results_log import ROOT, Log, run


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--budget", type=int, default=20200)
    ap.add_argument("--scenario", default="paper-open")
    ap.add_argument("--pairs", default="ga-fs,ga-cc,ga-asd,qpso-fs,qpso-cc,qpso-asd")
    ap.add_argument("--out", default="study-rows.jsonl")
    a = ap.parse_args()
    path = os.path.join(ROOT, "scenarios", a.scenario + ".toml")
    log = Log(a.out)
    record, done = log.record, log.done

    refined = record(f"{a.scenario}|graph", lambda: {"cost": run(["plan", path, "--algo", "graph", "--json"])["refined"]["time_s"]})["cost"]
    print(f"| planner | best mean (s) | best std | evaluations mean | time mean (s) | std | gap of the mean to the baseline |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for pair in a.pairs.split(","):
        algo, scheme = pair.split("-")
        costs, evals, walls = [], [], []
        for s in range(a.runs):
            def one():
                d = run(["plan", path, "--algo", algo, "--scheme", scheme, "--json", "--no-baseline",
                         "--backend", "cpu", "--quiet", "--preset", "auto", "--init", "random",
                         "--budget", str(a.budget), "--seed", str(s)])
                return {"cost": d["best_cost_s"], "evaluations": d["evaluations"], "wall_s": d["wall_s"]}

            r = record(f"{a.scenario}|{pair}|{a.budget}|{s}", one)
            costs.append(r["cost"] if r["cost"] is not None else float("inf"))
            evals.append(r["evaluations"])
            walls.append(r["wall_s"])
        mean = statistics.mean(costs)
        print(f"| {algo.upper()}-{scheme.upper()} search, {a.budget:,} | {mean:,.1f} | {statistics.pstdev(costs):,.1f} "
              f"| {statistics.mean(evals):,.0f} | {statistics.mean(walls):.3f} | {statistics.pstdev(walls):.3f} "
              f"| {100 * (mean - refined) / refined:+.3f} % |")


if __name__ == "__main__":
    main()
