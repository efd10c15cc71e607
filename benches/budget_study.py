#!/usr/bin/env python3
"""Gap against budget for each optimizer variant on the bundled scenarios (issue #12).

Runs the release binary (`cargo build --release` first; `ASDPLAN_BIN` names another) and prints a Markdown table of the
median and worst excess over two floors, per variant and budget:

- the family floor: the graph baseline's spline-family time (`plan --algo graph`);
- the scheme floor: the best path found within the scheme's own gene bounds, estimated
  as the best of every run below plus a dedicated run seeded with the baseline's fit
  clamped into the bounds (an upper bound on the true floor).

    python3 benches/budget_study.py [--seeds 0,1,2] [--budgets 20000,100000,400000]
        [--scenarios paper-open,...] [--out results.jsonl]

Every run is one `asdplan plan ... --json --no-baseline --backend cpu`; results are appended to
--out as JSON lines, so an interrupted study can be resumed (runs already there are
skipped).
"""
import argparse
import os
import statistics
import sys

from results_log import ROOT, Log, run

# A variant: its label and the flags it adds to `plan` (the budget is added per run).
VARIANTS = [
    ("paper (one run, budget-limited)", ["--preset", "paper"]),
    ("search (1-8 islands of 50, alternating restarts, L-BFGS + CMA-ES polish)", ["--preset", "auto", "--init", "random"]),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--budgets", default="20000,100000,400000")
    ap.add_argument("--scenarios", default="paper-open,paper-fixed,paper-propagated,paper-moving")
    ap.add_argument("--algos", default="qpso,ga")
    ap.add_argument("--out", default="budget-study.jsonl")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    budgets = [int(b) for b in a.budgets.split(",")]
    log = Log(a.out)
    record, done = log.record, log.done

    for sc in a.scenarios.split(","):
        path = os.path.join(ROOT, "scenarios", sc + ".toml")
        g = record(f"{sc}|graph", lambda: {"cost": run(["plan", path, "--algo", "graph", "--json"])["spline_family"]["time_s"]})
        for algo in a.algos.split(","):
            base = ["plan", path, "--algo", algo, "--scheme", "asd", "--json", "--no-baseline", "--backend", "cpu", "--quiet"]

            def one(flags):
                d = run(base + flags)
                return {"cost": d["best_cost_s"], "evaluations": d["evaluations"]}

            # Seeded from the baseline, which `--no-baseline` (in `base`) would skip.
            seeded = [f for f in base if f != "--no-baseline"]

            def floor_run():
                d = run(seeded + ["--preset", "auto", "--init", "baseline", "--budget", str(max(budgets))])
                return {"cost": d["best_cost_s"], "evaluations": d["evaluations"]}

            record(f"{sc}|{algo}|floor", floor_run)
            for label, flags in VARIANTS:
                for b in budgets:
                    if flags[1] == "paper" and b > 20200:
                        continue  # one paper run spends 20,200 evaluations; more buys nothing
                    for s in seeds:
                        extra = ["--budget", str(b)] if flags[1] != "paper" else []
                        record(f"{sc}|{algo}|{label}|{b}|{s}", lambda: one(flags + extra + ["--seed", str(s)]))
            print(f"{sc} {algo} done", file=sys.stderr)

    # The table.
    print("| scenario | optimizer | variant | budget | median / worst over the scheme floor | median / worst over the family floor | scheme floor over the family floor |")
    print("|---|---|---|---:|---:|---:|---:|")
    for sc in a.scenarios.split(","):
        fam = done[f"{sc}|graph"]["cost"]
        # The scheme (ASD) floor: the best any run of either optimizer found within its bounds.
        runs = [r for k, r in done.items() if k.startswith(f"{sc}|") and not k.endswith("|graph") and r["cost"] is not None]
        floor = min(r["cost"] for r in runs)
        for algo in a.algos.split(","):
            for label, flags in VARIANTS:
                for b in budgets:
                    cs = [done[k]["cost"] for k in done if k.startswith(f"{sc}|{algo}|{label}|{b}|")]
                    if not cs:
                        continue
                    cs = [c if c is not None else float("inf") for c in cs]
                    pct = lambda ref: [100 * (c - ref) / ref for c in cs]
                    ps, pf = pct(floor), pct(fam)
                    print(f"| {sc} | {algo.upper()}-ASD | {label} | {b:,} | {statistics.median(ps):+.3f} / {max(ps):+.3f} % "
                          f"| {statistics.median(pf):+.3f} / {max(pf):+.3f} % | {100 * (floor - fam) / fam:+.3f} % |")


if __name__ == "__main__":
    main()
