#!/usr/bin/env python3
"""Writes the gridded-current files the repository bundles (MODEL.md §15).

    pip install netCDF4 numpy
    python3 scripts/make_grids.py

- scenarios/double-gyre.nc: the time-periodic double gyre (Shadden, Lekien and Marsden
  2005; the flow Lolla and Lermusiaux use for time-optimal planning) over a 200 x 100 km
  domain off the US east coast, 3-hourly for two days, with an island; CMEMS-like layout
  (NetCDF-4, deflate, int16 packed `uo`/`vo`, time/depth/latitude/longitude).
- tests/data/grids/*.nc: small fixtures, each exercising other rules of §15:
  cmems.nc (NetCDF-4, packed int16, _FillValue, depth axis, hours since 1950),
  hycom.nc (NetCDF-4, water_u/water_v, 0..360 longitudes, missing_value, decreasing lat),
  projected.nc (NetCDF-3 classic, x/y in km, y decreasing, cm/s floats, valid_range,
  seconds since an ISO date with Z, no depth), and projected-offset.nc, the same with its
  axes shifted as an operational grid's are (placed by `domain.origin_xy`, MODEL.md §17),
  projected-a.nc / projected-b.nc, its first and last two frames (a forecast in two
  files), and projected-seconds.nc, its time axis in plain `second` with no date (CROCO);
  norkyst.nc, a NorKyst-800-like polar stereographic grid (MET Norway's CF grid_mapping and
  PROJ string, X/Y in metres far from 0, int16 packed `x_sea_water_velocity`: along the
  grid's axes, MODEL.md §17) placed by its origin's lon/lat, and lcc-east.nc, a Lambert
  conformal grid 21 degrees from its central meridian with eastward/northward components
  (turned onto the grid by the mapping's angle to north, about 13 degrees there);
  curvilinear.nc, a NEMO-like curvilinear lon/lat grid (2-D nav_lon/nav_lat, no 1-D axes,
  rotated 25 degrees and bent; curvilinear-a.nc / curvilinear-b.nc, its first two frames
  and its last: a curvilinear forecast in two files), and croco.nc, a CROCO-like C-grid (u on eta_rho x xi_u, v on
  eta_v x xi_rho, s-levels, mask_rho, a varying `angle`, time in plain seconds), and
  croco-xy.nc, the same on x_rho/y_rho metres with `spherical = 0` (an idealised ROMS run);
  tidal.nc, two days of hourly tidal frames for a mission of hours (the reader keeps the
  frames from the start to its bound on the arrival, MODEL.md §17).

The fields are analytic, so a test can say what any point's current should be; the files
are regenerated bit for bit by this script (fixed values, no randomness).
"""

import math
import os
import sys

import numpy as np
from netCDF4 import Dataset
from pyproj import CRS, Transformer

R = 6371008.8
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def cells_per_degree(lat0, cell_m):
    k = R * math.pi / 180.0
    return k * math.cos(math.radians(lat0)) / cell_m, k / cell_m


def double_gyre(x, y, t, speed=1.0, eps=0.25, period_s=86400.0):
    """Velocity (m/s) at nondimensional (x, y) in [0, 2] x [0, 1] and time t (s):
    psi = (speed / pi) sin(pi f(x, t)) sin(pi y), f = e(t) x^2 + (1 - 2 e(t)) x,
    e(t) = eps sin(2 pi t / period); u = -dpsi/dy, v = dpsi/dx (peaks: speed, 1.5 speed)."""
    w = 2 * math.pi / period_s
    s = eps * np.sin(w * t)
    f = s * x * x + (1 - 2 * s) * x
    df = 2 * s * x + (1 - 2 * s)
    u = -speed * np.sin(math.pi * f) * np.cos(math.pi * y)
    v = speed * np.cos(math.pi * f) * np.sin(math.pi * y) * df
    return u, v


def write_cmems_layout(path, title, lons, lats, hours_since_1950, velocity, land):
    """A NetCDF-4 file in the CMEMS layout: time/depth/latitude/longitude, one depth, uo/vo
    int16 packed by 0.001 m/s with a fill value, zlib; `velocity(k, comp)` (m/s, `[lat,
    lon]`) at frame k, NaN-free, `land` (`[lat, lon]`, bool) filled."""
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.title = title
        nc.Conventions = "CF-1.8"
        nc.createDimension("time", len(hours_since_1950))
        nc.createDimension("depth", 1)
        nc.createDimension("latitude", len(lats))
        nc.createDimension("longitude", len(lons))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "hours since 1950-01-01 00:00:00"
        t.calendar = "gregorian"
        t[:] = hours_since_1950
        d = nc.createVariable("depth", "f4", ("depth",))
        d.units = "m"
        d[:] = [0.494]
        la = nc.createVariable("latitude", "f8", ("latitude",))
        la.units = "degrees_north"
        la[:] = lats
        lo = nc.createVariable("longitude", "f8", ("longitude",))
        lo.units = "degrees_east"
        lo[:] = lons
        for name, sn, comp in (("uo", "eastward_sea_water_velocity", 0),
                               ("vo", "northward_sea_water_velocity", 1)):
            var = nc.createVariable(name, "i2", ("time", "depth", "latitude", "longitude"),
                                    zlib=True, complevel=6, shuffle=True, fill_value=-32767)
            var.standard_name = sn
            var.units = "m s-1"
            var.scale_factor = 0.001
            var.add_offset = 0.0
            var.set_auto_maskandscale(False)
            raw = np.empty((len(hours_since_1950), 1, len(lats), len(lons)), dtype=np.int16)
            for k in range(len(hours_since_1950)):
                q = np.round(velocity(k, comp) / 0.001).astype(np.int16)
                q[land] = -32767
                raw[k, 0] = q
            var[:] = raw


def write_double_gyre():
    lon0, lat0, cell_m = -70.0, 38.0, 1000.0
    kx, ky = cells_per_degree(lat0, cell_m)
    step = 1.0 / 25.0
    lons = np.round(np.arange(-70.04, -70.0 + 200.0 / kx + 2 * step, step), 6)
    lats = np.round(np.arange(37.96, 38.0 + 100.0 / ky + 2 * step, step), 6)
    times_h = np.arange(0, 49, 3, dtype=np.float64)  # hours since the first frame
    base_h = (np.datetime64("2026-12-13T00:00") - np.datetime64("1950-01-01T00:00")) / np.timedelta64(1, "h")
    X, Y = np.meshgrid((lons - lon0) * kx, (lats - lat0) * ky)  # cells
    xn, yn = X / 100.0, Y / 100.0  # 100 cells per nondimensional unit
    # An island: land where it is within 8 cells of (120, 55).
    island = (X - 120.0) ** 2 + (Y - 55.0) ** 2 <= 8.0 ** 2
    path = os.path.join(ROOT, "scenarios", "double-gyre.nc")
    write_cmems_layout(path, "Time-periodic double gyre with an island (asdplan scripts/make_grids.py)",
                       lons, lats, base_h + times_h,
                       lambda k, comp: double_gyre(xn, yn, times_h[k] * 3600.0)[comp], island)
    print("wrote", path, os.path.getsize(path), "bytes")


def eddy_forecast(x, y, t):
    """Velocity (m/s) at (x, y) metres and t seconds of a drifting-eddy forecast: a
    meandering eastward jet (psi = -U L tanh((y - y_c) / L), its axis y_c a wave travelling
    east) and three Gaussian eddies (psi = G exp(-|r - r_k(t)|^2 / R^2)) drifting across it;
    u = -dpsi/dy, v = dpsi/dx by central differences of 1 m on the analytic psi."""
    jet_u, jet_l = 1.3, 9000.0
    wave_a, wave_k, wave_c = 14000.0, 2.0 * math.pi / 90000.0, 0.35
    eddies = (  # centre at t = 0 (m), drift (m/s), G (m^2/s), R (m)
        ((40000.0, 72000.0), (0.30, -0.12), 16000.0, 11000.0),
        ((95000.0, 30000.0), (-0.20, 0.15), -15000.0, 10000.0),
        ((125000.0, 62000.0), (-0.25, -0.05), 13000.0, 9000.0),
    )

    def psi(x, y):
        yc = 50000.0 + wave_a * np.sin(wave_k * (x - wave_c * t))
        p = -jet_u * jet_l * np.tanh((y - yc) / jet_l)
        for (x0, y0), (dx, dy), g, r in eddies:
            xc, yc0 = x0 + dx * t, y0 + dy * t
            p = p + g * np.exp(-((x - xc) ** 2 + (y - yc0) ** 2) / r ** 2)
        return p

    h = 1.0
    u = -(psi(x, y + h) - psi(x, y - h)) / (2 * h)
    v = (psi(x + h, y) - psi(x - h, y)) / (2 * h)
    return u, v


def write_eddies():
    """tests/data/forecasts/eddies.nc: 36 hours of hourly frames of a drifting-eddy forecast
    (`eddy_forecast`, peaks near 2.2 m/s) with a coast along the south and an island, in
    the CMEMS layout (int16 packed uo/vo with scale and fill, zlib, time/depth/latitude/
    longitude, hours since 1950): the time-varying case where the default plan must come
    within 0.05 % of the level set's evaluator-confirmed path (MODEL.md §18)."""
    lon0, lat0 = 4.0, 42.0
    kx, ky = cells_per_degree(lat0, 1000.0)
    step = 1.0 / 48.0
    lons = np.round(np.arange(lon0 - step, lon0 + 160.0 / kx + 2 * step, step), 6)
    lats = np.round(np.arange(lat0 - step, lat0 + 100.0 / ky + 2 * step, step), 6)
    X, Y = np.meshgrid((lons - lon0) * kx, (lats - lat0) * ky)  # cells of 1 km
    coast = Y <= 9.0 + 4.0 * np.sin(X / 25.0)
    island = (X - 100.0) ** 2 + (Y - 72.0) ** 2 <= 6.0 ** 2
    land = coast | island
    hours = np.arange(37, dtype=np.float64)
    base = (np.datetime64("2026-12-20T00:00") - np.datetime64("1950-01-01T00:00")) / np.timedelta64(1, "h")
    folder = os.path.join(ROOT, "tests", "data", "forecasts")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, "eddies.nc")
    write_cmems_layout(path, "Drifting eddies across a meandering jet, with a coast and an island (asdplan scripts/make_grids.py)",
                       lons, lats, base + hours,
                       lambda k, comp: eddy_forecast(X * 1000.0, Y * 1000.0, hours[k] * 3600.0)[comp], land)
    print("wrote", path, os.path.getsize(path), "bytes")


def smooth(x, y, t):
    """A smooth test field in m/s at (x, y) cells and t seconds (not bilinear, so the
    interpolation is exercised)."""
    u = 0.6 * np.sin(0.07 * x + 0.5) * np.cos(0.05 * y) + 0.2 * np.cos(t / 7200.0)
    v = 0.4 * np.cos(0.06 * x) * np.sin(0.08 * y + 0.3) - 0.1 * np.sin(t / 5400.0)
    return u, v


def write_cmems():
    lon0, lat0 = 10.0, 43.0
    kx, ky = cells_per_degree(lat0, 1000.0)
    lons = np.round(np.arange(9.98, 10.0 + 40.0 / kx + 0.05, 1.0 / 48), 6)
    lats = np.round(np.arange(42.98, 43.0 + 30.0 / ky + 0.05, 1.0 / 48), 6)
    X, Y = np.meshgrid((lons - lon0) * kx, (lats - lat0) * ky)
    land = (X - 30.0) ** 2 + (Y - 8.0) ** 2 <= 5.0 ** 2
    hours = np.array([0.0, 1.0, 2.0, 3.0])
    base = (np.datetime64("2026-06-01T00:00") - np.datetime64("1950-01-01T00:00")) / np.timedelta64(1, "h")
    path = os.path.join(ROOT, "tests", "data", "grids", "cmems.nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", None)
        nc.createDimension("depth", 2)
        nc.createDimension("latitude", len(lats))
        nc.createDimension("longitude", len(lons))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "hours since 1950-01-01"
        t[:] = base + hours
        d = nc.createVariable("depth", "f4", ("depth",))
        d.units = "m"
        d[:] = [0.5, 10.0]
        nc.createVariable("latitude", "f4", ("latitude",))[:] = lats
        nc["latitude"].units = "degrees_north"
        nc.createVariable("longitude", "f4", ("longitude",))[:] = lons
        nc["longitude"].units = "degrees_east"
        # f4 axes: the reader must use the file's (rounded) values, as the reference does.
        for name, sn, comp in (("uo", "eastward_sea_water_velocity", 0),
                               ("vo", "northward_sea_water_velocity", 1)):
            var = nc.createVariable(name, "i2", ("time", "depth", "latitude", "longitude"),
                                    zlib=True, fill_value=-32767)
            var.standard_name = sn
            var.units = "m s-1"
            var.scale_factor = 0.0006103702
            var.add_offset = 0.01
            var.set_auto_maskandscale(False)
            raw = np.empty((len(hours), 2, len(lats), len(lons)), dtype=np.int16)
            for k, h in enumerate(hours):
                for z in range(2):
                    vel = smooth(X, Y, h * 3600.0)[comp] * (1.0 - 0.3 * z)
                    q = np.round((vel - 0.01) / 0.0006103702).astype(np.int16)
                    q[land] = -32767
                    raw[k, z] = q
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_hycom():
    lon0, lat0 = -75.0, 30.0  # a 0..360 grid about 285 E
    kx, ky = cells_per_degree(lat0, 2000.0)
    lons = np.round(np.arange(284.98, 285.0 + 30.0 / kx + 0.05, 0.02), 6)
    lats = np.round(np.arange(30.0 + 20.0 / ky + 0.04, 29.97, -0.02), 6)  # decreasing
    X, Y = np.meshgrid((lons - 360.0 - lon0) * kx, (lats - lat0) * ky)
    land = ((X > 24.0) & (Y > 14.0)) | ((X - 15.0) ** 2 + (Y - 9.0) ** 2 <= 3.0 ** 2)
    hours = np.array([0.0, 3.0, 6.0])
    base = (np.datetime64("2026-12-13T00:00") - np.datetime64("2000-01-01T00:00")) / np.timedelta64(1, "h")
    path = os.path.join(ROOT, "tests", "data", "grids", "hycom.nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", len(hours))
        nc.createDimension("depth", 1)
        nc.createDimension("lat", len(lats))
        nc.createDimension("lon", len(lons))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "hours since 2000-01-01 00:00:00"
        t.calendar = "standard"
        t[:] = base + hours
        nc.createVariable("depth", "f8", ("depth",))[:] = [0.0]
        nc.createVariable("lat", "f8", ("lat",))[:] = lats
        nc["lat"].units = "degrees_north"
        nc.createVariable("lon", "f8", ("lon",))[:] = lons
        nc["lon"].units = "degrees_east"
        for name, comp in (("water_u", 0), ("water_v", 1)):
            var = nc.createVariable(name, "i2", ("time", "depth", "lat", "lon"), zlib=True)
            var.units = "m/s"
            var.scale_factor = 0.001
            var.add_offset = 0.0
            var.missing_value = np.int16(-30000)
            var.set_auto_maskandscale(False)
            raw = np.empty((len(hours), 1, len(lats), len(lons)), dtype=np.int16)
            for k, h in enumerate(hours):
                vel = smooth(X, Y, h * 3600.0)[comp]
                q = np.round(vel / 0.001).astype(np.int16)
                q[land] = -30000
                raw[k, 0] = q
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_projected(name="projected", offset_km=(0.0, 0.0), frames=slice(None),
                    time_units="seconds since 2026-12-13T06:00:00Z"):
    """The projected fixture; with `offset_km`, the same grid with its axes shifted, as an
    operational grid whose X/Y do not start at 0 (placed by `domain.origin_xy`); with
    `frames`, only those of its frames (a forecast in several files); with `time_units`
    "second", a time axis with no date, as CROCO writes."""
    xs_km = np.arange(-2.0, 41.0, 2.5)
    ys_km = np.arange(32.0, -3.0, -2.5)  # decreasing
    X, Y = np.meshgrid(xs_km, ys_km)  # cells of 1 km = km
    land = (X - 10.0) ** 2 + (Y - 22.0) ** 2 <= 3.0 ** 2
    secs = np.array([0.0, 1800.0, 3600.0, 7200.0])[frames]
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    with Dataset(path, "w", format="NETCDF3_CLASSIC") as nc:
        nc.createDimension("time", len(secs))
        nc.createDimension("y", len(ys_km))
        nc.createDimension("x", len(xs_km))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = time_units
        t[:] = secs
        nc.createVariable("x", "f8", ("x",))[:] = xs_km + offset_km[0]
        nc["x"].units = "km"
        nc.createVariable("y", "f8", ("y",))[:] = ys_km + offset_km[1]
        nc["y"].units = "km"
        for name, comp in (("u", 0), ("v", 1)):
            var = nc.createVariable(name, "f4", ("time", "y", "x"))
            var.units = "cm/s"
            var.valid_range = np.array([-500.0, 500.0], dtype=np.float32)
            var.set_auto_maskandscale(False)
            raw = np.empty((len(secs), len(ys_km), len(xs_km)), dtype=np.float32)
            for k, s in enumerate(secs):
                vel = smooth(X, Y, s)[comp] * 100.0
                vel[land] = 9999.0  # outside valid_range: missing
                raw[k] = vel
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_tidal():
    """tidal.nc: two days of hourly frames of an M2-like tidal current over a small projected
    grid (x/y in metres), for a mission far shorter than the forecast: the reader keeps only
    the frames from the start to its bound on the arrival (MODEL.md §17)."""
    xs = np.arange(0.0, 13000.0, 1000.0)
    ys = np.arange(0.0, 11000.0, 1000.0)
    X, Y = np.meshgrid(xs, ys)
    secs = np.arange(48) * 3600.0
    w = 2.0 * math.pi / (12.42 * 3600.0)
    path = os.path.join(ROOT, "tests", "data", "grids", "tidal.nc")
    with Dataset(path, "w", format="NETCDF3_CLASSIC") as nc:
        nc.createDimension("time", len(secs))
        nc.createDimension("y", len(ys))
        nc.createDimension("x", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "seconds since 2026-12-14 00:00:00"
        t[:] = secs
        nc.createVariable("x", "f8", ("x",))[:] = xs
        nc["x"].units = "m"
        nc.createVariable("y", "f8", ("y",))[:] = ys
        nc["y"].units = "m"
        u = nc.createVariable("u", "f8", ("time", "y", "x"))
        v = nc.createVariable("v", "f8", ("time", "y", "x"))
        u.units = v.units = "m/s"
        for k, s in enumerate(secs):
            u[k] = 0.4 * math.cos(w * s) + 0.01 * Y / 1000.0
            v[k] = 0.25 * math.sin(w * s) - 0.01 * X / 1000.0
    print("wrote", path, os.path.getsize(path), "bytes")


def write_tide_uniform():
    """tide-uniform.nc: a spatially uniform tidal current (M2, with a residual) over the
    paper's 100 x 100 km domain, hourly for a day: MODEL.md §18's closed form for `T*`
    (the least T with |D - S - integral of c| = V T, c linear between frames) is what the
    level set must meet on a time-varying NetCDF current."""
    xs = np.arange(0.0, 101000.0, 10000.0)
    ys = np.arange(0.0, 101000.0, 10000.0)
    secs = np.arange(25) * 3600.0
    w = 2.0 * math.pi / (12.42 * 3600.0)
    path = os.path.join(ROOT, "tests", "data", "grids", "tide-uniform.nc")
    with Dataset(path, "w", format="NETCDF3_CLASSIC") as nc:
        nc.createDimension("time", len(secs))
        nc.createDimension("y", len(ys))
        nc.createDimension("x", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "seconds since 2026-12-14 00:00:00"
        t[:] = secs
        nc.createVariable("x", "f8", ("x",))[:] = xs
        nc["x"].units = "m"
        nc.createVariable("y", "f8", ("y",))[:] = ys
        nc["y"].units = "m"
        u = nc.createVariable("u", "f8", ("time", "y", "x"))
        v = nc.createVariable("v", "f8", ("time", "y", "x"))
        u.units = v.units = "m/s"
        for k, s in enumerate(secs):
            u[k] = np.full((len(ys), len(xs)), 1.5 * math.cos(w * s))
            v[k] = np.full((len(ys), len(xs)), 1.0 * math.sin(w * s) - 0.5)
    print("wrote", path, os.path.getsize(path), "bytes")


def write_steady_xy(name, xs, ys, u, v, dtype):
    """tests/data/closed-forms/NAME: a steady current `(u, v)` (m/s, `[y, x]`) on projected
    axes `xs`, `ys` (m), one frame: the closed forms' grids."""
    path = os.path.join(ROOT, "tests", "data", "closed-forms", name)
    with Dataset(path, "w", format="NETCDF3_CLASSIC") as nc:
        nc.createDimension("time", 1)
        nc.createDimension("y", len(ys))
        nc.createDimension("x", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "seconds since 2026-12-14 00:00:00"
        t[:] = [0.0]
        nc.createVariable("x", "f8", ("x",))[:] = xs
        nc["x"].units = "m"
        nc.createVariable("y", "f8", ("y",))[:] = ys
        nc["y"].units = "m"
        nu = nc.createVariable("u", dtype, ("time", "y", "x"))
        nv = nc.createVariable("v", dtype, ("time", "y", "x"))
        nu.units = nv.units = "m/s"
        nu[0] = u
        nv[0] = v
    print("wrote", path, os.path.getsize(path), "bytes")


SHEAR_RATE = 2e-5


def write_shear():
    """closed-forms/shear.nc (beside the reader fixtures: a plain projected grid, for the
    level set's closed forms): Zermelo's linear shear u = s (y - 50 km), v = 0 (s = 2e-5 1/s, so -1 m/s
    at the south edge to +1 at the north), steady, over the paper's 100 x 100 km domain on
    10-km nodes: bilinear interpolation is exact for it, so the least time is Zermelo's
    (heading d theta/dt = -s cos^2 theta, shot to D), a closed form the level set must meet
    in a current that varies in space (MODEL.md §18)."""
    xs = np.arange(0.0, 101000.0, 10000.0)
    ys = np.arange(0.0, 101000.0, 10000.0)
    u = np.repeat((SHEAR_RATE * (ys - 50000.0))[:, None], len(xs), axis=1)
    write_steady_xy("shear.nc", xs, ys, u, np.zeros((len(ys), len(xs))), "f8")


JET = dict(u=1.3, width=9000.0, amplitude=14000.0, wavelength=90000.0, axis=50000.0)


def write_jet():
    """closed-forms/jet.nc: a steady meandering jet, psi = -U L tanh((y - y_c(x)) / L),
    y_c = 50 km + A sin(2 pi x / lambda) (U = 1.3 m/s, L = 9 km, A = 14 km, lambda = 90 km):
    u = U sech^2, v = U sech^2 y_c'(x), sampled exactly on 500-m nodes over 160 x 100 km.
    Its least time has no closed form; the test shoots the extremal of Zermelo's heading
    equation on the same formula (RK4) and the level set must meet it, in a current that
    strains the front (MODEL.md §18)."""
    xs = np.arange(0.0, 160001.0, 500.0)
    ys = np.arange(0.0, 100001.0, 500.0)
    X, Y = np.meshgrid(xs, ys)
    k = 2.0 * math.pi / JET["wavelength"]
    yc = JET["axis"] + JET["amplitude"] * np.sin(k * X)
    s = 1.0 / np.cosh((Y - yc) / JET["width"]) ** 2
    u = JET["u"] * s
    v = JET["u"] * s * JET["amplitude"] * k * np.cos(k * X)
    write_steady_xy("jet.nc", xs, ys, u, v, "f4")


def write_vortex_wind():
    """closed-forms/vortex-wind.nc: Bryson and Ho's vortex wind w = (y h, -x h), h = exp(-x^2 - y^2 +
    1/4), in units of 1 km and 1 km per 1000 s (so 1 m/s), on 20-m nodes over [-3, 3]^2 km,
    steady: with V = 1 m/s from (-2, 0) to (0.5, -1.6) km the least time is 3,519.7397 s
    (3.5197397 in their units; 3.6820085, the value often published, is a second, local
    extremal), a closed form for the level set in a current that turns (MODEL.md §18)."""
    km = np.linspace(-3.0, 3.0, 301)
    x, y = np.meshgrid(km, km)
    h = np.exp(-x * x - y * y + 0.25)
    write_steady_xy("vortex-wind.nc", km * 1000.0, km * 1000.0, y * h, -x * h, "f4")



ZLEVEL_DEPTHS = [0.0, 100.0, 200.0, 400.0]
ZLEVEL_SPEEDS = [1.5, 1.0, 0.5, 0.0]
ZLEVEL_TURN_DEG = [0.0, 30.0, 60.0, 90.0]


def write_zlevel(name="zlevel", hours=(0.0,)):
    """zlevel.nc: a z-level grid for 3-D scenarios (MODEL.md §19) over the paper's 100 x 100
    km domain: four levels (0, 100, 200, 400 m, positive down), on each a uniform current
    that weakens and turns with depth (1.5 m/s east at the surface, 1.0 at 30 degrees, 0.5
    at 60, none at 400 m), and a sea floor that rises eastwards: the 400 m level is land
    from x = 60 km, the 200 m level from x = 80 km (missing values, as a model writes
    them), so a deep path to the east meets the floor.

    With several `hours` (zlevel-tide.nc), frame n's current is level k's scaled by
    1 + 0.5 sin(2 pi h / 12) and turned a further 15 degrees per frame, so each segment's
    current depends on when the vehicle passes it as well as how deep."""
    xs = np.arange(0.0, 101000.0, 5000.0)
    ys = np.arange(0.0, 101000.0, 5000.0)
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    X, _ = np.meshgrid(xs, ys)
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", len(hours))
        nc.createDimension("depth", len(ZLEVEL_DEPTHS))
        nc.createDimension("y", len(ys))
        nc.createDimension("x", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "seconds since 2026-12-14 00:00:00"
        t[:] = [3600.0 * h for h in hours]
        d = nc.createVariable("depth", "f8", ("depth",))
        d.units = "m"
        d.positive = "down"
        d[:] = ZLEVEL_DEPTHS
        nc.createVariable("x", "f8", ("x",))[:] = xs
        nc["x"].units = "m"
        nc.createVariable("y", "f8", ("y",))[:] = ys
        nc["y"].units = "m"
        for name_, comp in (("u", 0), ("v", 1)):
            var = nc.createVariable(name_, "f8", ("time", "depth", "y", "x"), fill_value=-9999.0)
            var.units = "m/s"
            for n, h in enumerate(hours):
                scale = 1.0 + 0.5 * math.sin(2.0 * math.pi * h / 12.0) if len(hours) > 1 else 1.0
                turn = 15.0 * n
                for k, (z, sp, a) in enumerate(zip(ZLEVEL_DEPTHS, ZLEVEL_SPEEDS, ZLEVEL_TURN_DEG)):
                    ang = math.radians(a + turn)
                    c = scale * sp * (math.cos(ang) if comp == 0 else math.sin(ang))
                    level = np.ma.masked_array(np.full(X.shape, c), mask=np.zeros(X.shape, bool))
                    if z >= 400.0:
                        level.mask |= X >= 60000.0
                    if z >= 200.0:
                        level.mask |= X >= 80000.0
                    var[n, k] = level
    print("wrote", path, os.path.getsize(path), "bytes")


NORKYST = {
    "grid_mapping_name": "polar_stereographic",
    "latitude_of_projection_origin": 90.0,
    "straight_vertical_longitude_from_pole": 70.0,
    "standard_parallel": 60.0,
    "false_easting": 3192800.0,
    "false_northing": 1784000.0,
    "proj4": "+proj=stere +ellps=WGS84 +lat_0=90.0 +lat_ts=60.0 +x_0=3192800 +y_0=1784000 +lon_0=70",
}
LCC = {
    "grid_mapping_name": "lambert_conformal_conic",
    "standard_parallel": [33.0, 45.0],
    "latitude_of_projection_origin": 23.0,
    "longitude_of_central_meridian": -96.0,
    "semi_major_axis": 6378137.0,
    "inverse_flattening": 298.257222101,
}


def write_mapped(name, attrs, origin_lonlat, east_north, file_attrs=None, gm_ref="projection"):
    """A projected grid with a CF grid mapping (MODEL.md §17): nodes every 1600 m on round
    X/Y far from 0, covering a 40 x 30 cell domain of 800 m whose cell (0, 0) is at
    `origin_lonlat`; 4 hourly frames, int16 packed, a disc of land. With `east_north`, the
    file's components are eastward/northward, and the field is defined east/north;
    otherwise they are along the grid's X/Y. `file_attrs` (the mapping written, when not
    `attrs`) and `gm_ref` (what the velocities' grid_mapping names) make the bad files."""
    cf = {k: v for k, v in attrs.items() if k != "proj4"}
    if "semi_major_axis" in cf:
        crs = CRS.from_cf(cf)
    else:
        crs = CRS.from_proj4(attrs["proj4"])
    fwd = Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
    x0, y0 = fwd.transform(*origin_lonlat)
    cell = 800.0
    xs = np.floor(x0 / 1600.0) * 1600.0 + np.arange(-2, 24) * 1600.0
    ys = np.floor(y0 / 1600.0) * 1600.0 + np.arange(-2, 19) * 1600.0
    X, Y = np.meshgrid((xs - x0) / cell, (ys - y0) / cell)  # cells
    land = (X - 12.0) ** 2 + (Y - 21.0) ** 2 <= 2.5 ** 2
    hours = np.arange(4, dtype=np.float64) + 491_000.0  # hours since 1970: 2026-01-05 08:00
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", len(hours))
        nc.createDimension("Y", len(ys))
        nc.createDimension("X", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "hours since 1970-01-01 00:00:00 +00:00"
        t[:] = hours
        for axis, vals, sn in (("X", xs, "projection_x_coordinate"),
                               ("Y", ys, "projection_y_coordinate")):
            var = nc.createVariable(axis, "f8", (axis,))
            var.units = "m"
            var.standard_name = sn
            var[:] = vals
        gm = nc.createVariable("projection", "i4")
        for k, v in (file_attrs or attrs).items():
            gm.setncattr(k, v)
        names = (("u_eastward", "eastward_sea_water_velocity"),
                 ("v_northward", "northward_sea_water_velocity")) if east_north else \
                (("u", "x_sea_water_velocity"), ("v", "y_sea_water_velocity"))
        for comp, (vname, sn) in enumerate(names):
            var = nc.createVariable(vname, "i2", ("time", "Y", "X"), zlib=True, fill_value=-32767)
            var.standard_name = sn
            var.units = "m s-1"
            var.scale_factor = 0.001
            var.grid_mapping = gm_ref
            var.set_auto_maskandscale(False)
            raw = np.empty((len(hours), len(ys), len(xs)), dtype=np.int16)
            for k in range(len(hours)):
                vel = smooth(X, Y, k * 3600.0)[comp] + (0.25 if comp == 0 else -0.1)
                packed = np.round(vel / 0.001).astype(np.int16)
                packed[land] = -32767
                raw[k] = packed
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def curvi_nodes(nx, ny, lon0, lat0, cell_m, theta_deg, bend, a0, b0):
    """Node lon/lat of a lattice 2 cells apart from (a0, b0) in its own axes, rotated by
    theta and bent by `bend` cells: a grid with no 1-D axes whose cells are all convex."""
    kx, ky = cells_per_degree(lat0, cell_m)
    th = math.radians(theta_deg)
    a, b = np.meshgrid(np.arange(nx) * 2.0 + a0, np.arange(ny) * 2.0 + b0)
    x = a * math.cos(th) - b * math.sin(th) + bend * np.sin(b / 9.0)
    y = a * math.sin(th) + b * math.cos(th) + bend * np.sin(a / 11.0)
    return lon0 + x / kx, lat0 + y / ky, x, y


def write_curvilinear(name="curvilinear", frames=slice(None)):
    """The NEMO-like curvilinear fixture; with `frames`, only those of its three frames (a
    curvilinear forecast in several files)."""
    lon, lat, X, Y = curvi_nodes(30, 28, -70.0, 40.0, 1000.0, 25.0, 1.5, -6.0, -22.0)
    ny, nx = lon.shape
    land = (X - 14.0) ** 2 + (Y - 20.0) ** 2 <= 2.5 ** 2
    ks = list(range(3))[frames]
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time_counter", len(ks))
        nc.createDimension("y", ny)
        nc.createDimension("x", nx)
        t = nc.createVariable("time_counter", "f8", ("time_counter",))
        t.units = "seconds since 2026-12-13 00:00:00"
        t[:] = [k * 3600.0 for k in ks]
        for name, vals, sn, units in (("nav_lon", lon, "longitude", "degrees_east"),
                                      ("nav_lat", lat, "latitude", "degrees_north")):
            var = nc.createVariable(name, "f8", ("y", "x"))
            var.standard_name, var.units = sn, units
            var[:] = vals
        for comp, (name, sn) in enumerate((("uo", "eastward_sea_water_velocity"),
                                           ("vo", "northward_sea_water_velocity"))):
            var = nc.createVariable(name, "f4", ("time_counter", "y", "x"), fill_value=1e20)
            var.standard_name, var.units, var.coordinates = sn, "m/s", "nav_lat nav_lon"
            raw = np.empty((len(ks), ny, nx), dtype=np.float32)
            for i, k in enumerate(ks):
                vel = smooth(X, Y, k * 3600.0)[comp]
                vel = np.where(land, 1e20, vel)
                raw[i] = vel
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_curvilinear_zlevel():
    """curvilinear-zlevel.nc: the curvilinear fixture's nodes and frames with a depth axis
    (`deptht`, z-levels at 0, 50 and 150 m, positive down, as NEMO writes them) for 3-D
    scenarios (MODEL.md §19): level k's current is the 2-D fixture's times 1.0, 0.6, 0.2,
    the island is land at every level, and the 150 m level is land east of X = 25 km too (a
    floor at 150 m there)."""
    lon, lat, X, Y = curvi_nodes(30, 28, -70.0, 40.0, 1000.0, 25.0, 1.5, -6.0, -22.0)
    ny, nx = lon.shape
    island = (X - 14.0) ** 2 + (Y - 20.0) ** 2 <= 2.5 ** 2
    depths, scale = [0.0, 50.0, 150.0], [1.0, 0.6, 0.2]
    path = os.path.join(ROOT, "tests", "data", "grids", "curvilinear-zlevel.nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time_counter", 3)
        nc.createDimension("deptht", len(depths))
        nc.createDimension("y", ny)
        nc.createDimension("x", nx)
        t = nc.createVariable("time_counter", "f8", ("time_counter",))
        t.units = "seconds since 2026-12-13 00:00:00"
        t[:] = [k * 3600.0 for k in range(3)]
        d = nc.createVariable("deptht", "f8", ("deptht",))
        d.units, d.positive = "m", "down"
        d[:] = depths
        for name, vals, sn, units in (("nav_lon", lon, "longitude", "degrees_east"),
                                      ("nav_lat", lat, "latitude", "degrees_north")):
            var = nc.createVariable(name, "f8", ("y", "x"))
            var.standard_name, var.units = sn, units
            var[:] = vals
        for comp, (name, sn) in enumerate((("uo", "eastward_sea_water_velocity"),
                                           ("vo", "northward_sea_water_velocity"))):
            var = nc.createVariable(name, "f4", ("time_counter", "deptht", "y", "x"), fill_value=1e20)
            var.standard_name, var.units, var.coordinates = sn, "m/s", "nav_lat nav_lon"
            raw = np.empty((3, len(depths), ny, nx), dtype=np.float32)
            for k in range(3):
                for lev, (z, f) in enumerate(zip(depths, scale)):
                    land = island | ((X > 25.0) if z >= 150.0 else False)
                    raw[k, lev] = np.where(land, 1e20, f * smooth(X, Y, k * 3600.0)[comp])
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_croco(name="croco", fault=None, cartesian=False, native=False):
    """The C-grid fixture; `fault` "fold" swaps two nodes' positions (cells that fold),
    "shape" gives v one xi point too few (a C-grid whose shapes do not fit), both in bad/;
    `cartesian`, an idealised ROMS run's: `spherical = 0` and x_rho/y_rho in metres;
    `native`, the same values as CROCO itself writes them: u on (eta_rho, xi_u), v on
    (eta_v, xi_rho), 1-D grid-index variables xi_rho, eta_rho, xi_u, eta_v (axis X/Y,
    c_grid_axis_shift, no units) and lon_u/lat_u named by u's `coordinates`."""
    lon, lat, X, Y = curvi_nodes(28, 26, -3.0, 47.0, 1000.0, -20.0, 1.0, -14.0, -6.0)
    if fault == "fold":
        lon[10, 10], lon[10, 11] = lon[10, 11], lon[10, 10]
    ny, nx = lon.shape
    # The xi axis turns with the grid: angle from east to xi, radians, varying a little.
    angle = np.full((ny, nx), math.radians(-20.0)) + 0.05 * np.sin(X / 13.0)
    mask = np.ones((ny, nx))
    mask[(X - 12.0) ** 2 + (Y - 20.0) ** 2 <= 2.5 ** 2] = 0.0
    secs = np.array([0.0, 1800.0, 3600.0, 7200.0]) + 864000.0
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        for d, n in (("time", len(secs)), ("s_rho", 3), ("eta_rho", ny), ("xi_rho", nx),
                     ("eta_u", ny), ("xi_u", nx - 1), ("eta_v", ny - 1),
                     ("xi_v", nx - (1 if fault == "shape" else 0))):
            if not (native and d in ("eta_u", "xi_v")):
                nc.createDimension(d, n)
        if native:
            for d, n, axis, shift in (("xi_rho", nx, "X", None), ("eta_rho", ny, "Y", None),
                                      ("xi_u", nx - 1, "X", 0.5), ("eta_v", ny - 1, "Y", 0.5)):
                var = nc.createVariable(d, "f4", (d,))
                var.long_name = f"{'x' if axis == 'X' else 'y'}-dimension of the grid"
                var.standard_name = f"{'x' if axis == 'X' else 'y'}_grid_index"
                var.axis = axis
                if shift is not None:
                    var.c_grid_axis_shift = shift
                var[:] = np.arange(n, dtype=np.float32) + 1.0 + (shift or 0.0)
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "second"
        t[:] = secs
        where = (("x_rho", X * 1000.0), ("y_rho", Y * 1000.0)) if cartesian else \
            (("lon_rho", lon), ("lat_rho", lat))
        for name, vals in where + (("mask_rho", mask), ("angle", angle)):
            var = nc.createVariable(name, "f8", ("eta_rho", "xi_rho"))
            var[:] = vals
        if cartesian:
            nc.createVariable("spherical", "i4", ())[...] = 0
            nc["x_rho"].units = nc["y_rho"].units = "meter"
        else:
            nc["lon_rho"].standard_name = "longitude"
            nc["lat_rho"].standard_name = "latitude"
        nc["angle"].units = "radians"
        # Velocities along xi/eta at the u and v points, s-levels bottom (0) to surface (2).
        Xu, Yu = 0.5 * (X[:, :-1] + X[:, 1:]), 0.5 * (Y[:, :-1] + Y[:, 1:])
        Xv, Yv = 0.5 * (X[:-1, :] + X[1:, :]), 0.5 * (Y[:-1, :] + Y[1:, :])
        if fault == "shape":
            Xv, Yv = Xv[:, 1:], Yv[:, 1:]
        u_dims = ("time", "s_rho", "eta_rho" if native else "eta_u", "xi_u")
        v_dims = ("time", "s_rho", "eta_v", "xi_rho" if native else "xi_v")
        if native:
            for p, dims, (A, B) in (("u", u_dims[2:], (0.5 * (lon[:, :-1] + lon[:, 1:]),
                                                         0.5 * (lat[:, :-1] + lat[:, 1:]))),
                                    ("v", v_dims[2:], (0.5 * (lon[:-1, :] + lon[1:, :]),
                                                         0.5 * (lat[:-1, :] + lat[1:, :])))):
                for c, vals in (("lon", A), ("lat", B)):
                    var = nc.createVariable(f"{c}_{p}", "f8", dims)
                    var.units = "degree_east" if c == "lon" else "degree_north"
                    var[:] = vals
        for name, dims, (PX, PY), comp in (("u", u_dims, (Xu, Yu), 0),
                                           ("v", v_dims, (Xv, Yv), 1)):
            var = nc.createVariable(name, "f4", dims)
            var.units = "meter second-1"
            if native:
                var.coordinates = f"lat_{name} lon_{name}"
            raw = np.empty((len(secs), 3) + PX.shape, dtype=np.float32)
            for k, sec in enumerate(secs):
                for s in range(3):
                    raw[k, s] = smooth(PX, PY, sec - secs[0])[comp] * (0.5 + 0.25 * s)
            var[:] = raw
    print("wrote", path, os.path.getsize(path), "bytes")


def write_croco_s(name="croco-s", without=None):
    """A 3-D C-grid on CF s-coordinates (ocean_s_coordinate_g2, hc = 0, so each level's
    depth is h C(s)), x_rho/y_rho metres, angle 0: the floor h deepens northwards, linear in
    y, from 60 m to 348 m; u = 0.6 - 0.002 z and v = 0.3 - 0.001 z at every level's own
    depth z, so the current is linear in depth wherever a node's levels bracket it.
    `without` leaves that variable out (bad/)."""
    lon, lat, X, Y = curvi_nodes(24, 19, -3.0, 47.0, 1000.0, 0.0, 0.0, -4.0, -4.0)
    ny, nx = X.shape
    h = 60.0 + 8.0 * (Y + 4.0)
    n = 6
    s_rho = (np.arange(n) - n + 0.5) / n
    cs_r = s_rho * (1.2 + 0.2 * s_rho)
    depth = h[None, :, :] * -cs_r[:, None, None]  # (s, eta, xi), bottom level first
    path = os.path.join(ROOT, "tests", "data", "grids", name + ".nc")
    with Dataset(path, "w", format="NETCDF4") as nc:
        for d, k in (("time", 1), ("s_rho", n), ("eta_rho", ny), ("xi_rho", nx),
                     ("eta_u", ny), ("xi_u", nx - 1), ("eta_v", ny - 1), ("xi_v", nx)):
            nc.createDimension(d, k)
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "second"
        t[:] = [0.0]
        s = nc.createVariable("s_rho", "f8", ("s_rho",))
        s.standard_name = "ocean_s_coordinate_g2"
        s.positive = "up"
        s.formula_terms = "s: s_rho C: Cs_r eta: zeta depth: h depth_c: hc"
        s[:] = s_rho
        nc.createVariable("Cs_r", "f8", ("s_rho",))[:] = cs_r
        nc.createVariable("hc", "f8", ())[...] = 0.0
        nc.createVariable("Vtransform", "i4", ())[...] = 2
        for vname, vals in (("x_rho", X * 1000.0), ("y_rho", Y * 1000.0), ("h", h),
                            ("mask_rho", np.ones((ny, nx))), ("angle", np.zeros((ny, nx)))):
            if vname != without:
                nc.createVariable(vname, "f8", ("eta_rho", "xi_rho"))[:] = vals
                if vname != "mask_rho":
                    nc[vname].units = "radians" if vname == "angle" else "meter"
        nc.createVariable("spherical", "i4", ())[...] = 0
        u = nc.createVariable("u", "f8", ("time", "s_rho", "eta_u", "xi_u"))
        u.units = "meter second-1"
        u[0] = 0.6 - 0.002 * depth[:, :, :-1]
        v = nc.createVariable("v", "f8", ("time", "s_rho", "eta_v", "xi_v"))
        v.units = "meter second-1"
        v[0] = 0.3 - 0.001 * 0.5 * (depth[:, :-1, :] + depth[:, 1:, :])
    print("wrote", path, os.path.getsize(path), "bytes")


def write_norkyst_full(path):
    """A NorKyst-sized forecast for measurements, not bundled (7 MB): 301 x 201 nodes of
    800 m on MET Norway's polar stereographic grid, 67 hourly frames, int16 packed
    `x_sea_water_velocity`, a disc of land; cell (0, 0) of a 125 x 100 cell domain at
    (4.5 E, 59.8 N). `python3 scripts/make_grids.py --norkyst-full PATH` writes it."""
    crs = CRS.from_proj4(NORKYST["proj4"])
    fwd = Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
    x0, y0 = fwd.transform(4.5, 59.8)
    xs = np.floor(x0 / 800) * 800 + np.arange(-20, 281) * 800.0
    ys = np.floor(y0 / 800) * 800 + np.arange(-20, 181) * 800.0
    X, Y = np.meshgrid((xs - x0) / 800, (ys - y0) / 800)
    with Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension("time", 67)
        nc.createDimension("Y", len(ys))
        nc.createDimension("X", len(xs))
        t = nc.createVariable("time", "f8", ("time",))
        t.units = "seconds since 1970-01-01 00:00:00 +00:00"
        t[:] = 1767600000.0 + 3600.0 * np.arange(67)
        for a, v in (("X", xs), ("Y", ys)):
            var = nc.createVariable(a, "f8", (a,))
            var.units = "m"
            var[:] = v
        gm = nc.createVariable("projection_stere", "i4")
        for k, v in NORKYST.items():
            gm.setncattr(k, v)
        land = (X - 60) ** 2 + (Y - 50) ** 2 <= 8 ** 2
        for comp, (n, sn) in enumerate((("u", "x_sea_water_velocity"), ("v", "y_sea_water_velocity"))):
            var = nc.createVariable(n, "i2", ("time", "Y", "X"), zlib=True, fill_value=-32767)
            var.standard_name, var.units = sn, "m s-1"
            var.scale_factor = 0.001
            var.grid_mapping = "projection_stere"
            var.set_auto_maskandscale(False)
            for k in range(67):
                vel = smooth(X * 3, Y * 3, k * 3600.0)[comp] * 0.8
                p = np.round(vel / 0.001).astype(np.int16)
                p[land] = -32767
                var[k] = p
    print("wrote", path, os.path.getsize(path), "bytes")


def write_mapped_bad():
    """Grid mappings that cannot be used (MODEL.md §17), each in bad/."""
    write_mapped("bad/gm_missing", NORKYST, (5.0, 60.0), False, gm_ref="crs")
    write_mapped("bad/gm_unknown", NORKYST, (5.0, 60.0), False,
                 file_attrs={"grid_mapping_name": "rotated_latitude_longitude",
                             "grid_north_pole_latitude": 40.0,
                             "grid_north_pole_longitude": -170.0})
    write_mapped("bad/gm_proj", NORKYST, (5.0, 60.0), False,
                 file_attrs={"proj4": "+proj=bogus +lat_0=90"})


def write_bad():
    """Tiny NetCDF-3 files that each break one rule of §15, for the bad-input tests."""
    folder = os.path.join(ROOT, "tests", "data", "grids", "bad")
    os.makedirs(folder, exist_ok=True)

    def make(name, x=None, units="m/s", tunits="seconds since 2026-12-13 00:00:00",
             calendar=None, names=("u", "v"), v_dims=("time", "y", "x")):
        xs = np.arange(-1.0, 42.0, 3.0) if x is None else np.array(x, dtype=float)
        ys = np.arange(-1.0, 33.0, 3.0)
        with Dataset(os.path.join(folder, name), "w", format="NETCDF3_CLASSIC") as nc:
            nc.createDimension("time", 2)
            nc.createDimension("y", len(ys))
            nc.createDimension("x", len(xs))
            t = nc.createVariable("time", "f8", ("time",))
            t.units = tunits
            if calendar:
                t.calendar = calendar
            t[:] = [0.0, 3600.0]
            nc.createVariable("x", "f8", ("x",))[:] = xs
            nc["x"].units = "km"
            nc.createVariable("y", "f8", ("y",))[:] = ys
            nc["y"].units = "km"
            for n, dims in ((names[0], ("time", "y", "x")), (names[1], v_dims)):
                var = nc.createVariable(n, "f4", dims)
                var.units = units
                var[:] = np.full([len({"time": [0, 0], "y": ys, "x": xs}[d]) for d in dims], 0.1)

    make("units.nc", units="knots")
    make("nonmonotonic.nc", x=[-1.0, 5.0, 3.0] + list(np.arange(8.0, 45.0, 3.0)))
    make("time_units.nc", tunits="fortnights since 2026-12-13")
    make("calendar.nc", calendar="noleap")
    make("no_velocity.nc", names=("foo", "bar"))
    make("dims.nc", v_dims=("y", "x"))
    print("wrote", folder)


if __name__ == "__main__" and len(sys.argv) == 3 and sys.argv[1] == "--norkyst-full":
    write_norkyst_full(sys.argv[2])
    sys.exit(0)

if __name__ == "__main__":
    os.makedirs(os.path.join(ROOT, "tests", "data", "grids"), exist_ok=True)
    write_double_gyre()
    write_cmems()
    write_hycom()
    write_projected()
    write_projected("projected-offset", (-2952.8, 1250.0))
    write_projected("projected-a", frames=slice(0, 2))
    write_projected("projected-b", frames=slice(2, 4))
    write_projected("projected-seconds", time_units="second")
    write_tidal()
    write_tide_uniform()
    write_shear()
    write_vortex_wind()
    write_jet()
    write_eddies()
    write_zlevel()
    write_curvilinear_zlevel()
    write_zlevel("zlevel-tide", hours=[3.0 * n for n in range(9)])
    write_mapped("norkyst", NORKYST, (5.0, 60.0), east_north=False)
    write_mapped("lcc-east", LCC, (-75.0, 40.0), east_north=True)
    write_mapped_bad()
    write_curvilinear()
    write_curvilinear("curvilinear-a", slice(0, 2))
    write_curvilinear("curvilinear-b", slice(2, 3))
    write_croco()
    write_croco("croco-xy", cartesian=True)
    write_croco("croco-native", native=True)
    write_croco_s()
    write_croco_s("bad/croco_s_no_h", without="h")
    write_croco("bad/croco_fold", "fold")
    write_croco("bad/croco_shape", "shape")
    write_bad()
