"""A plan drawn over its current field with xarray and matplotlib, notebook style.

    python python/examples/plot_plan_over_field.py [SCENARIO] [--out plan.png]

The field comes from the scenario's NetCDF file through xarray (its first frame and depth,
on the file's own axes: longitude/latitude or projected metres); the plan from
`asdplan.plan`, its path in metres from the domain's cell (0, 0), put on the file's axes by
MODEL.md §15's local projection about `domain.origin_lonlat` where the file is geographic.
"""

import importlib.util
import sys

# Every package this example needs, checked before anything runs (a plan takes seconds).
_missing = [m for m in ['matplotlib', 'numpy', 'xarray', 'netCDF4'] if importlib.util.find_spec(m) is None]
if _missing:
    sys.exit(f"this example needs {', '.join(_missing)}: pip install \"./python[examples]\"")

import argparse
import math
from pathlib import Path

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

import asdplan  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "double-gyre.toml"))
    ap.add_argument("--out", default="plan-over-field.png")
    ap.add_argument("--budget", type=int, default=None)
    a = ap.parse_args()

    s = asdplan.Scenario.from_file(a.scenario)
    r = asdplan.plan(s, seed=0, budget=a.budget)
    path = r.path  # x_m, y_m, t_s

    cfg = tomllib.loads(Path(a.scenario).read_text()) if tomllib else {}
    grid = cfg.get("current", {}).get("grid", {}).get("file")
    fig, ax = plt.subplots(figsize=(8, 5))
    xs, ys = path[:, 0], path[:, 1]
    xlabel, ylabel = "x (m)", "y (m)"
    if grid:
        ds = xr.open_dataset(Path(a.scenario).parent / grid)
        uname = next(n for n in ("u", "uo", "water_u", "u_eastward") if n in ds)
        vname = next(n for n in ("v", "vo", "water_v", "v_northward") if n in ds)
        u, v = ds[uname], ds[vname]
        for dim in u.dims[:-2]:
            u, v = u.isel({dim: 0}), v.isel({dim: 0})
        yname, xname = u.dims[-2:]
        x, y = ds[xname].values, ds[yname].values
        if "lat" in yname:
            # MODEL.md §15: the local equirectangular projection about cell (0, 0).
            lon0, lat0 = cfg["domain"]["origin_lonlat"]
            r_earth = 6371008.8
            ys = lat0 + np.degrees(path[:, 1] / r_earth)
            xs = lon0 + np.degrees(path[:, 0] / (r_earth * math.cos(math.radians(lat0))))
            xlabel, ylabel = "longitude (deg)", "latitude (deg)"
        speed = np.hypot(u.values, v.values)
        mesh = ax.pcolormesh(x, y, speed, shading="auto", cmap="Blues")
        fig.colorbar(mesh, ax=ax, label="current speed (m/s), first frame")
        step = max(1, len(x) // 25)
        ax.quiver(x[::step], y[::step], u.values[::step, ::step], v.values[::step, ::step], color="0.3")
    path = np.column_stack([xs, ys])
    ax.plot(path[:, 0], path[:, 1], "r-", lw=2, label=f"plan: {r.best_cost_s:.0f} s")
    ax.plot(path[0, 0], path[0, 1], "go", label="S")
    ax.plot(path[-1, 0], path[-1, 1], "k*", ms=12, label="D")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{s.name}: asdplan's plan over the field")
    ax.legend(loc="best")
    fig.savefig(a.out, dpi=120, bbox_inches="tight")
    print(f"wrote {a.out}: {s.name}, {r.best_cost_s:.1f} s")


if __name__ == "__main__":
    main()
