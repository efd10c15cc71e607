#!/usr/bin/env python3
"""The current of a real model file at random points and times, read by xarray with the
model's own conventions: what `asdplan current` must print for the corpus test
(tests/all/corpus.rs) to compare at 1e-6 m/s.

    pip install xarray scipy netCDF4 numpy
    python3 scripts/corpus_reference.py SCENARIO.toml OUT.json [COUNT]

SCENARIO is a skeleton from `asdplan grid-info FILE --scenario` (its start time the
file's first frame). OUT gets {"points": [[x, y, t], ...], "expected": [[u, v] | null]}:
cells, cells, seconds after the first frame; m/s along the domain's x and y, null where a
corner of the point's cell is land.

Independent of the Rust reader in what could go wrong there: xarray decodes the file
(scale, offset and fill by CF, its own code); the layout is decided here from the
velocities' dimensions; space and time are interpolated by xarray's `interp` (scipy's
multilinear `interpn`), not by a located cell; on a C-grid the components are averaged to
rho points and turned by `angle` with numpy slicing, and the points are placed by the
forward bilinear map of a chosen quadrilateral (so the reader's inverse map is what is
tested), not found by search.
"""

import json
import math
import os
import random
import sys
import tomllib

import numpy as np
import xarray as xr

R = 6371008.8
UNIT_S = {"second": 1, "seconds": 1, "minute": 60, "minutes": 60, "hour": 3600,
          "hours": 3600, "day": 86400, "days": 86400}


def horizontal(var):
    return tuple(var.dims[-2:])


def places(ds, dim):
    """Whether `dim` has a 1-D coordinate with units (CROCO's grid indices have none)."""
    if dim not in ds.variables or ds[dim].ndim != 1:
        return False
    attrs = ds[dim].attrs
    return "grid_index" not in attrs.get("standard_name", "") and bool(attrs.get("units", ""))


def level(var, depth_index):
    """The chosen level's dimension and index: s-levels count from the bottom."""
    if var.ndim < 4:
        return None, None
    d = var.dims[1]
    n = var.sizes[d]
    return d, (n - 1 - depth_index) if d.startswith("s_") else depth_index


def frames(ds, var):
    """The time axis's raw values and seconds per unit."""
    t = ds[var.dims[0]]
    unit = t.attrs["units"].split(" since ")[0].strip()
    return np.asarray(t.values, dtype=np.float64), UNIT_S[unit]


def take(var, depth_index):
    d, k = level(var, depth_index)
    a = var.isel({d: k}) if d else var
    return a.astype(np.float64)


def rectilinear(ds, sc, u, v, count, rng):
    dom, g = sc["domain"], sc["current"]["grid"]
    if u.attrs.get("standard_name", "").startswith("eastward_"):
        raise SystemExit("eastward components on a projected grid: not handled here")
    ydim, xdim = horizontal(u)
    per = {"m": 1.0, "metre": 1.0, "meter": 1.0, "km": 1000.0}
    mx, my = per[ds[xdim].attrs["units"]], per[ds[ydim].attrs["units"]]
    x0, y0 = dom.get("origin_xy", [0.0, 0.0])
    cell = dom["cell_size_m"]
    ua, va = take(u, g.get("depth_index", 0)), take(v, g.get("depth_index", 0))
    tdim = u.dims[0]
    land = ua.isnull().any(tdim) | va.isnull().any(tdim)
    ua, va = ua.where(~land), va.where(~land)
    raw, scale = frames(ds, u)
    points, expected = [], []
    for _ in range(count):
        x = rng.uniform(0.01, 0.99) * dom["width"]
        y = rng.uniform(0.01, 0.99) * dom["height"]
        t = rng.uniform(0.0, (raw[-1] - raw[0]) * scale)
        at = {tdim: raw[0] + t / scale, xdim: (x0 + x * cell) / mx, ydim: (y0 + y * cell) / my}
        cu, cv = float(ua.interp(at)), float(va.interp(at))
        points.append([x, y, t])
        expected.append(None if math.isnan(cu) or math.isnan(cv) else [cu, cv])
    return points, expected


def c_grid(ds, sc, u, v, count, rng):
    dom, g = sc["domain"], sc["current"]["grid"]
    k = g.get("depth_index", 0)
    ua, va = take(u, k).values, take(v, k).values
    lon, lat = ds["lon_rho"].values.astype(np.float64), ds["lat_rho"].values.astype(np.float64)
    ny, nx = lon.shape
    if ua.shape[-2:] != (ny, nx - 1) or va.shape[-2:] != (ny - 1, nx):
        raise SystemExit(f"u {ua.shape} and v {va.shape} are not a C-grid on rho {lon.shape}")
    nt = ua.shape[0]
    ur = np.full((nt, ny, nx), np.nan)
    vr = np.full((nt, ny, nx), np.nan)
    ur[:, 1:-1, 1:-1] = 0.5 * (ua[:, 1:-1, :-1] + ua[:, 1:-1, 1:])
    vr[:, 1:-1, 1:-1] = 0.5 * (va[:, :-1, 1:-1] + va[:, 1:, 1:-1])
    land = np.isnan(ur).any(axis=0) | np.isnan(vr).any(axis=0)
    if "mask_rho" in ds:
        land |= ds["mask_rho"].values == 0
    ur[:, land] = np.nan
    vr[:, land] = np.nan
    ang = ds["angle"].values.astype(np.float64)
    ue = ur * np.cos(ang) - vr * np.sin(ang)
    vn = ur * np.sin(ang) + vr * np.cos(ang)
    raw, scale = frames(ds, u)
    coords = {"time": raw, "eta": np.arange(ny, dtype=float), "xi": np.arange(nx, dtype=float)}
    UE = xr.DataArray(ue, dims=("time", "eta", "xi"), coords=coords)
    VN = xr.DataArray(vn, dims=("time", "eta", "xi"), coords=coords)
    lon0, lat0 = dom["origin_lonlat"]
    cell = dom["cell_size_m"]
    points, expected = [], []
    while len(points) < count:
        i, j = rng.randrange(nx - 1), rng.randrange(ny - 1)
        fx, fy = rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)

        def blend(a):
            return ((1 - fx) * (1 - fy) * a[j, i] + fx * (1 - fy) * a[j, i + 1]
                    + (1 - fx) * fy * a[j + 1, i] + fx * fy * a[j + 1, i + 1])

        # MODEL.md §15's equirectangular frame about the origin: affine in lon and lat, so
        # the quadrilateral's bilinear map in lon/lat is the one in cells.
        x = (blend(lon) - lon0) * math.pi / 180 * R * math.cos(math.radians(lat0)) / cell
        y = (blend(lat) - lat0) * math.pi / 180 * R / cell
        if not (0.01 * dom["width"] < x < 0.99 * dom["width"]
                and 0.01 * dom["height"] < y < 0.99 * dom["height"]):
            continue
        t = rng.uniform(0.0, (raw[-1] - raw[0]) * scale)
        at = {"time": raw[0] + t / scale, "eta": j + fy, "xi": i + fx}
        cu, cv = float(UE.interp(at)), float(VN.interp(at))
        points.append([x, y, t])
        expected.append(None if math.isnan(cu) or math.isnan(cv) else [cu, cv])
    return points, expected


def main():
    scenario_path, out_path = sys.argv[1], sys.argv[2]
    count = int(sys.argv[3]) if len(sys.argv) > 3 else 200
    sc = tomllib.load(open(scenario_path, "rb"))
    g = sc["current"]["grid"]
    path = os.path.join(os.path.dirname(os.path.abspath(scenario_path)), g["file"])
    ds = xr.open_dataset(path, decode_times=False)
    u, v = ds[g.get("u", "u")], ds[g.get("v", "v")]
    rng = random.Random(20261218)
    if horizontal(u) != horizontal(v):
        points, expected = c_grid(ds, sc, u, v, count, rng)
    elif all(places(ds, d) for d in horizontal(u)):
        points, expected = rectilinear(ds, sc, u, v, count, rng)
    else:
        raise SystemExit(f"{path}: a curvilinear grid with collocated u, v: not in the corpus yet")
    with open(out_path, "w") as f:
        json.dump({"points": points, "expected": expected}, f)


if __name__ == "__main__":
    main()
