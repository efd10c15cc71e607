"""Writes tests/data/ensemble: five members of a jet forecast (MODEL.md §20) on one
projected grid (x, y in metres, like tidal.nc) and one time axis, and two members that
break the rules (another grid, other times) for the error tests.

Member k's jet runs east along y_k with peak U_k and a slow meander; member 3's peak is
above the vehicle's 2 m/s, so a path that crosses its core heads into a current too
strong (MODEL.md §4) in that member only. Run from the repository root:
python3 scripts/make_ensemble.py
"""
import numpy as np
import netCDF4

OUT = "tests/data/ensemble"
X = np.arange(0.0, 60_001.0, 2000.0)
Y = np.arange(0.0, 40_001.0, 2000.0)
T = np.arange(0.0, 3) * 86_400.0
PEAKS = [1.2, 1.5, 0.9, 2.6, 1.1]
CORES = [18_000.0, 22_000.0, 15_000.0, 20_000.0, 25_000.0]


def write(name, x, y, t, peak, core):
    d = netCDF4.Dataset(f"{OUT}/{name}", "w", format="NETCDF3_CLASSIC")
    d.createDimension("time", len(t))
    d.createDimension("y", len(y))
    d.createDimension("x", len(x))
    for n, vals, units in [("time", t, "seconds since 2026-12-14 00:00:00"), ("x", x, "m"), ("y", y, "m")]:
        v = d.createVariable(n, "f8", (n,))
        v.units = units
        v[:] = vals
    xx, yy = np.meshgrid(x, y)
    u = np.empty((len(t), len(y), len(x)))
    v = np.empty_like(u)
    for k, tk in enumerate(t):
        centre = core + 3000.0 * np.sin(2 * np.pi * (xx / 40_000.0 + tk / 172_800.0))
        u[k] = peak * np.exp(-(((yy - centre) / 5000.0) ** 2))
        v[k] = 0.1 * np.cos(2 * np.pi * xx / 40_000.0)
    for n, vals in [("u", u), ("v", v)]:
        var = d.createVariable(n, "f8", ("time", "y", "x"))
        var.units = "m/s"
        var[:] = vals
    d.close()


for k, (peak, core) in enumerate(zip(PEAKS, CORES)):
    write(f"jet-{k}.nc", X, Y, T, peak, core)
write("jet-other-grid.nc", np.arange(0.0, 60_001.0, 3000.0), Y, T, 1.0, 20_000.0)
write("jet-other-times.nc", X, Y, T + 3600.0, 1.0, 20_000.0)
