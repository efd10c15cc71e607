"""scipy's differential evolution with asdplan's evaluator as a vectorised fitness function.

    python python/examples/differential_evolution.py [SCENARIO] [--maxiter N] [--popsize K]

`Scenario.evaluate_genes` costs a whole generation in one call (the GIL released, the
evaluator made once and reused), so `vectorized=True` hands it every candidate at once.
Infeasible paths (NaN cost) get a penalty above any feasible time. Prints the best travel
time beside the planner's own default plan on the same scenario.
"""

import importlib.util
import sys

# Every package this example needs, checked before anything runs (a plan takes seconds).
_missing = [m for m in ['numpy', 'scipy'] if importlib.util.find_spec(m) is None]
if _missing:
    sys.exit(f"this example needs {', '.join(_missing)}: pip install \"./python[examples]\"")

import argparse
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

import asdplan

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "paper-fixed.toml"))
    ap.add_argument("--maxiter", type=int, default=200)
    ap.add_argument("--popsize", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--backend", default="auto")
    a = ap.parse_args()

    s = asdplan.Scenario.from_file(a.scenario)
    bounds = s.gene_bounds("asd")
    # The still-water straight line, ten times over: worse than any feasible path.
    penalty = 10.0 * s.straight_distance_m / s.speed_mps
    calls = [0]

    def fitness(genes_by_column):
        # scipy passes (genes, S) when vectorized; asdplan takes (S, genes).
        r = s.evaluate_genes(np.ascontiguousarray(genes_by_column.T), scheme="asd", backend=a.backend)
        calls[0] += genes_by_column.shape[1]
        return np.where(r["feasible"], r["cost_s"], penalty)

    res = differential_evolution(
        fitness,
        bounds=[tuple(b) for b in bounds],
        maxiter=a.maxiter,
        popsize=a.popsize,
        seed=a.seed,
        vectorized=True,
        updating="deferred",
        polish=False,
        tol=0.0,
    )
    best = s.evaluate_genes(res.x[None, :], scheme="asd", backend="cpu")
    print(f"{s.name}: differential evolution, {calls[0]} paths evaluated")
    if best["feasible"][0]:
        print(f"  best travel time {best['cost_s'][0]:.1f} s (f64 CPU re-timing)")
    else:
        print(f"  no feasible path found (best candidate: {best['reason'][0]})")
    plan = asdplan.plan(s, seed=a.seed, backend=a.backend)
    print(f"  asdplan's default plan: {plan.best_cost_s:.1f} s, {plan.evaluations} evaluations")


if __name__ == "__main__":
    main()
