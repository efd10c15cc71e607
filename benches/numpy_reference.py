"""A straightforward vectorised numpy version of MODEL.md §2-6, the yardstick the
foundation issue measures the Rust CPU evaluator against. Same random ASD population
layout as `asdplan bench` (not the same draws). Prints paths/s.

    python3 benches/numpy_reference.py scenarios/paper-open.toml 2000
"""
import math
import sys
import time
import tomllib

import numpy as np


def basis_matrix(m, k, n_knots):
    n = m + 1
    k = min(k, n)
    interior = n - k
    t = [0.0] * (k + 1) + [j / (interior + 1) for j in range(1, interior + 1)] + [1.0] * (k + 1)
    us = [i / (n_knots + 1) for i in range(n_knots + 1)] + [1.0]
    B = np.zeros((len(us), n + 1))
    for r, u in enumerate(us):
        s = n if u >= 1.0 else max(i for i in range(k, n + 1) if t[i] <= u)
        N = [1.0] + [0.0] * k
        left = [0.0] * (k + 1)
        right = [0.0] * (k + 1)
        for j in range(1, k + 1):
            left[j] = u - t[s + 1 - j]
            right[j] = t[s + j] - u
            saved = 0.0
            for q in range(j):
                tmp = N[q] / (right[q + 1] + left[j - q])
                N[q] = saved + right[q + 1] * tmp
                saved = left[j - q] * tmp
            N[j] = saved
        B[r, s - k : s + 1] = N
    return B


def main():
    sc = tomllib.load(open(sys.argv[1], "rb"))
    pop = int(sys.argv[2]) if len(sys.argv) > 2 else 2000
    m = sc["path"]["control_points"]
    N = sc["path"]["knots"]
    B = basis_matrix(m, sc["path"].get("degree", 3), N)
    S = np.array(sc["mission"]["start"])
    D = np.array(sc["mission"]["goal"])
    cell = sc["domain"].get("cell_size_m", 1000.0)
    V = sc["vehicle"]["speed_mps"]
    vs = sc["current"]["vortices"]
    cx = np.array([v["center"][0] for v in vs])
    cy = np.array([v["center"][1] for v in vs])
    eta = np.array([v["strength"] for v in vs])
    z2 = np.array([v["radius"] ** 2 for v in vs])
    rng = np.random.default_rng(0)
    l = np.linalg.norm(D - S) * cell
    th = np.radians(sc["path"]["theta_deg"])
    a = np.arange(1, m + 1)
    s = (a - 1 + rng.random((pop, m))) * l / m / cell
    ang = th[0] + rng.random((pop, m)) * (th[1] - th[0])
    P = np.empty((pop, m + 2, 2))
    P[:, 0] = S
    P[:, -1] = D
    P[:, 1:-1, 0] = S[0] + s * np.sin(ang)
    P[:, 1:-1, 1] = S[1] + s * np.cos(ang)

    t0 = time.perf_counter()
    chunk = 50
    costs = []
    for c0 in range(0, pop, chunk):
        K = np.einsum("ij,pjd->pid", B, P[c0 : c0 + chunk])
        d = np.diff(K, axis=1)
        mid = 0.5 * (K[:, 1:] + K[:, :-1])
        dx = mid[..., 0, None] - cx
        dy = mid[..., 1, None] - cy
        r2 = np.maximum(dx * dx + dy * dy, 1e-300)
        f = eta / (2 * math.pi * r2) * (1 - np.exp(-r2 / z2))
        u = (-f * dy).sum(-1)
        v = (f * dx).sum(-1)
        L = np.hypot(d[..., 0], d[..., 1])
        ux, uy = d[..., 0] / L, d[..., 1] / L
        cpar = u * ux + v * uy
        cperp = u * uy - v * ux
        disc = V * V - cperp**2
        g = cpar + np.sqrt(np.maximum(disc, 0))
        ok = (disc >= 0) & (g > 1e-9)
        T = np.where(ok.all(1), (L * cell / np.where(ok, g, 1)).sum(1), np.inf)
        costs.append(T)
    dt = time.perf_counter() - t0
    print(f"numpy: population {pop}: {pop / dt:.0f} paths/s ({dt:.2f} s)")


if __name__ == "__main__":
    main()
