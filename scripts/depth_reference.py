#!/usr/bin/env python3
"""An independent reading of MODEL.md §19 (3-D paths) for analytic currents: what `asdplan
eval` must print for `[x, y, z]` control points, computed another way, for the tests to
compare at 1e-9.

    python3 scripts/depth_reference.py tests/data/depth/reference.toml

Independent of the Rust code where it could go wrong: the spline is Cox-de Boor recursion
per coordinate (grid_reference.py's, not the evaluator's basis table); the current across a
segment is |c x d| from the 3-D cross product (the evaluator takes |c|^2 - (c.d)^2); the
pitch test compares the angle atan2(|dz|, h) with the limit (the evaluator squares
tangents). Paths are drawn from a fixed seed, in four families that between them meet every
reason, and written to `<scenario>.paths.json`; the §14 results to `<scenario>.expected.json`.
"""

import json
import math
import os
import random
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from grid_reference import basis, lamb  # noqa: E402  (the spline basis and Lamb vortices)


def spline3(polygon, degree, samples):
    n = len(polygon) - 1
    k = min(degree, n)
    interior = [j / (n - k + 1) for j in range(1, n - k + 1)]
    knots = [0.0] * (k + 1) + interior + [1.0] * (k + 1)
    pts = [polygon[0]]
    for s in range(1, samples + 1):
        t = s / (samples + 1)
        acc = [0.0, 0.0, 0.0]
        for i, p in enumerate(polygon):
            b = basis(i, k, t, knots)
            for c in range(3):
                acc[c] += b * p[c]
        pts.append(tuple(acc))
    pts.append(polygon[-1])
    return pts


def evaluate(sc, cps):
    m, dom, veh = sc["mission"], sc["domain"], sc["vehicle"]
    cell, depth = dom.get("cell_size_m", 1000.0), dom["depth_m"]
    s = (m["start"][0], m["start"][1], m.get("start_depth_m", 0.0))
    d = (m["goal"][0], m["goal"][1], m.get("goal_depth_m", 0.0))
    pts = spline3([s] + [tuple(c) for c in cps] + [d], sc["path"].get("degree", 3),
                  sc["path"]["knots"])
    V = veh["speed_mps"]
    pitch = math.radians(veh.get("max_pitch_deg", 30.0))
    H = sc.get("current", {}).get("decay_depth_m")
    taus, steep, too_strong = [0.0], False, False
    for a, b in zip(pts, pts[1:]):
        mx, my, mz = ((a[i] + b[i]) / 2 for i in range(3))
        cu, cv = lamb(sc, mx, my)
        f = math.exp(-mz / H) if H else 1.0
        cu, cv = cu * f, cv * f
        dx, dy, dz = (b[0] - a[0]) * cell, (b[1] - a[1]) * cell, b[2] - a[2]
        h = math.hypot(dx, dy)
        L = math.sqrt(h * h + dz * dz)
        if math.atan2(abs(dz), h) > pitch:
            steep = True
        if L == 0:
            taus.append(taus[-1])
            continue
        ux, uy, uz = dx / L, dy / L, dz / L
        cpar = cu * ux + cv * uy
        cross = (cv * uz, -cu * uz, cu * uy - cv * ux)
        cperp2 = sum(x * x for x in cross)
        disc = V * V - cperp2
        if disc < 0 or cpar + math.sqrt(disc) <= 1e-9:
            too_strong = True
            break
        taus.append(taus[-1] + L / (cpar + math.sqrt(disc)))
    fail = {"cost_s": None, "feasible": False, "travel_time_s": None}
    if too_strong:
        return {**fail, "reason": "current_too_strong"}
    if steep:
        return {**fail, "reason": "too_steep"}
    w, hgt = dom["width"], dom["height"]
    reason = None
    if any(not (0 <= p[0] <= w and 0 <= p[1] <= hgt and 0 <= p[2] <= depth) for p in pts):
        reason = "out_of_domain"
    else:
        for o in sc.get("obstacles", []):
            vel = o.get("velocity_mps", [0.0, 0.0])
            top, bottom = o.get("depth_m", [-math.inf, math.inf])
            for p, t in zip(pts, taus):
                if not top <= p[2] <= bottom:
                    continue
                cx = o["center"][0] + vel[0] / cell * t
                cy = o["center"][1] + vel[1] / cell * t
                r = 2 * o["sigma"] + o.get("growth_mps", 0.0) / cell * t
                if (p[0] - cx) ** 2 + (p[1] - cy) ** 2 <= r * r:
                    reason = "collision"
                    break
            if reason:
                break
    T = taus[-1]
    return {"cost_s": T if reason is None else None, "feasible": reason is None,
            "reason": reason, "travel_time_s": T}


def main():
    scenario_path = sys.argv[1]
    stem = scenario_path[: -len(".toml")]
    sc = tomllib.load(open(scenario_path, "rb"))
    rng = random.Random(19)
    m = sc["mission"]
    s, d = m["start"], m["goal"]
    k_cp = sc["path"]["control_points"]
    Z = sc["domain"]["depth_m"]
    paths = []
    for k in range(40):
        family, spread = k % 4, 0.01 + 0.12 * k / 40
        path = []
        for j in range(1, k_cp + 1):
            f = j / (k_cp + 1)
            x = s[0] + f * (d[0] - s[0]) + rng.uniform(-1, 1) * spread * 100
            y = s[1] + f * (d[1] - s[1]) + rng.uniform(-1, 1) * spread * 100
            z = {0: rng.uniform(150, Z), 1: rng.uniform(0, 20), 2: rng.uniform(200, 500),
                 3: rng.uniform(0, Z + 200)}[family]
            path.append([x, y, z])
        if family == 2:
            # The first control point a fifth of a cell from S, hundreds of metres deeper.
            path[0] = [s[0] + 0.2, s[1] + 0.1, path[0][2]]
        paths.append(path)
    with open(stem + ".paths.json", "w") as f:
        json.dump({"paths": paths}, f, indent=1)
    with open(stem + ".expected.json", "w") as f:
        json.dump({"results": [evaluate(sc, p) for p in paths]}, f, indent=1)


if __name__ == "__main__":
    main()
