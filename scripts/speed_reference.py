#!/usr/bin/env python3
"""An independent reading of MODEL.md §21's speed genes for a uniform current: what
`asdplan eval` must print (travel time and energy) for control points with `speeds_mps`,
computed another way, for the tests to compare at 1e-9.

    python3 scripts/speed_reference.py SCENARIO.toml PATHS.json

Independent of the Rust code where it could go wrong: the path and the speeds are scipy's
`BSpline` on the clamped uniform knots of §3 (the evaluator uses its own basis table), the
speed taken at each segment's midpoint parameter; the ground speed is
`c . d + sqrt(V^2 - |c x d|^2)` from numpy's cross product. Prints
`{"results": [{"travel_time_s": ..., "energy_wh": ...}, ...]}`.
"""

import json
import sys
import tomllib

import numpy as np
from scipy.interpolate import BSpline


def knots(n, k):
    interior = n - k
    return np.r_[[0.0] * (k + 1), [j / (interior + 1) for j in range(1, interior + 1)], [1.0] * (k + 1)]


def main(scenario_file, paths_file):
    s = tomllib.load(open(scenario_file, "rb"))
    cell = s["domain"].get("cell_size_m", 1000.0)
    path = s["path"]
    m, big_n = path["control_points"], path["knots"]
    k = min(path.get("degree", 3), m + 1)
    t = knots(m + 1, k)
    power = s["vehicle"]["power"]
    kk = power["propulsion_w"] / s["vehicle"]["speed_mps"] ** 3
    c = np.array(s.get("current", {}).get("background_mps", [0.0, 0.0]), float)
    u = np.array([i / (big_n + 1) for i in range(big_n + 1)] + [1.0])
    um = 0.5 * (u[:-1] + u[1:])
    p = json.load(open(paths_file))
    out = []
    for cps, speeds in zip(p["paths"], p["speeds_mps"]):
        poly = np.array([s["mission"]["start"]] + cps + [s["mission"]["goal"]], float)
        vpoly = np.array([speeds[0]] + speeds + [speeds[-1]], float)
        pts = BSpline(t, poly, k)(u)
        v = BSpline(t, vpoly, k)(um)
        d = np.diff(pts, axis=0) * cell
        length = np.linalg.norm(d, axis=1)
        unit = d / length[:, None]
        c_par = unit @ c
        c_perp = np.cross(np.broadcast_to(c, unit.shape), unit)
        g = c_par + np.sqrt(v * v - c_perp * c_perp)
        dt = length / g
        out.append(
            {
                "travel_time_s": float(dt.sum()),
                "energy_wh": float((dt * (power["hotel_w"] + kk * v**3)).sum() / 3600.0),
            }
        )
    print(json.dumps({"results": out}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
