#!/usr/bin/env python3
"""An independent implementation of MODEL.md §3-6 and §15 for gridded scenarios: what
`asdplan eval` must print, computed another way, for the tests to compare at 1e-9.

    pip install netCDF4 numpy pyproj
    python3 scripts/grid_reference.py tests/data/grids/cmems.toml [PATHS]

Independent of the Rust code in every step that could go wrong: netCDF4-python reads and
unpacks the file (its CF masking, not ours); the spline is Cox-de Boor recursion (not the
evaluator's basis table); the grid is interpolated in the file's own axes (lon/lat, with
each point's longitude shifted by 360 where the grid's convention differs), not in cells;
frame times come from Python's datetime; a CF grid mapping is pyproj's (`CRS.from_cf`, or
the file's PROJ string when CF gives no figure of the earth), and eastward components are
turned onto the grid by pyproj's meridian convergence, not by a finite difference. PATHS is a §14 paths file; without it, paths
are drawn from a fixed seed (32 of them) and written to `<scenario>.paths.json`. The §14 results go to
`<scenario>.expected.json`.
"""

import datetime as dt
import json
import math
import os
import random
import sys
import tomllib

import numpy as np
from netCDF4 import Dataset
from pyproj import CRS, Proj, Transformer

R = 6371008.8


def parse_date(text):
    t = text.strip()
    for suffix in (" UTC", "UTC", "Z"):
        if t.endswith(suffix):
            t = t[: -len(suffix)].strip()
    t = t.replace("T", " ")
    # A UTC offset (`+00:00`, `-0330`, `+1`) after the time: subtracted below.
    offset = dt.timedelta(0)
    head, sep, tail = t.rpartition(" ")
    if sep and tail[:1] in "+-" and tail[1:2].isdigit():
        sign = 1 if tail[0] == "+" else -1
        digits = tail[1:].replace(":", "")
        hh, mm = (int(digits[:-2]), int(digits[-2:])) if len(digits) > 2 else (int(digits), 0)
        offset = sign * dt.timedelta(hours=hh, minutes=mm)
        t = head
    date, _, time = t.partition(" ")
    y, m, d = (int(x) for x in date.split("-"))
    hh = mm = 0
    ss = 0.0
    if time:
        parts = time.split(":")
        hh, mm = int(parts[0]), int(parts[1])
        ss = float(parts[2]) if len(parts) > 2 else 0.0
    return (dt.datetime(y, m, d, hh, mm, tzinfo=dt.timezone.utc) + dt.timedelta(seconds=ss)
            - offset)


def velocity_names(nc, g):
    """The velocity variables: as the scenario names them, else by standard name, else by
    the usual names (MODEL.md §15, §17)."""

    def find(given, sns, names):
        if given:
            return given
        for sn in sns:
            for name, var in nc.variables.items():
                if getattr(var, "standard_name", None) == sn:
                    return name
        for n in names:
            if n in nc.variables:
                return n
        raise SystemExit("no velocity variable")

    return (find(g.get("u"), ["eastward_sea_water_velocity", "sea_water_x_velocity",
                              "x_sea_water_velocity"], ["uo", "water_u", "u"]),
            find(g.get("v"), ["northward_sea_water_velocity", "sea_water_y_velocity",
                              "y_sea_water_velocity"], ["vo", "water_v", "v"]))


def blend(ts, u, v, i, fx, j, fy, t):
    """Bilinear in the cell (i, j) at (fx, fy), linear in time between the frames that
    bracket t, the nearest frame outside them (MODEL.md §15)."""
    if len(ts) == 1 or t <= ts[0]:
        ks = [(0, 1.0)]
    elif t >= ts[-1]:
        ks = [(len(ts) - 1, 1.0)]
    else:
        k = int(np.searchsorted(ts, t, side="right")) - 1
        w = (t - ts[k]) / (ts[k + 1] - ts[k])
        ks = [(k, 1 - w), (k + 1, w)]
    out = [0.0, 0.0]
    for k, w in ks:
        for c, a in enumerate((u[k], v[k])):
            val = ((1 - fy) * ((1 - fx) * a[j, i] + fx * a[j, i + 1])
                   + fy * ((1 - fx) * a[j + 1, i] + fx * a[j + 1, i + 1]))
            out[c] += w * val
    return out


class Grid:
    def __init__(self, scenario, folder):
        g = scenario["current"]["grid"]
        dom = scenario["domain"]
        self.cell = dom.get("cell_size_m", 1000.0)
        self.width, self.height = dom["width"], dom["height"]
        self.origin = dom.get("origin_lonlat")
        self.origin_xy = dom.get("origin_xy", [0.0, 0.0])
        nc = Dataset(os.path.join(folder, g["file"]))
        nc.set_auto_maskandscale(True)

        un, vn = velocity_names(nc, g)
        u, v = nc[un], nc[vn]
        dims = u.dimensions
        depth = g.get("depth_index", 0)

        def take(var):
            a = var[:]
            a = np.ma.masked_invalid(a)
            if len(dims) == 4:
                a = a[:, depth]
            if len(dims) == 2:
                a = a[np.newaxis]
            units = var.units
            factor = 0.01 if units in ("cm s-1", "cm/s") else 1.0
            return np.ma.filled(a.astype(np.float64) * factor, np.nan)

        self.u, self.v = take(u), take(v)
        xname, yname = dims[-1], dims[-2]
        self.xv = np.asarray(nc[xname][:], dtype=np.float64)
        self.yv = np.asarray(nc[yname][:], dtype=np.float64)
        xunits = getattr(nc[xname], "units", "")
        self.geographic = xunits == "degrees_east" or xname.lower() in ("lon", "longitude")
        self.metres = {"km": 1000.0}.get(xunits, 1.0)
        # Increasing axes, data flipped to match.
        if self.xv[0] > self.xv[-1]:
            self.xv = self.xv[::-1]
            self.u, self.v = self.u[:, :, ::-1], self.v[:, :, ::-1]
        if self.yv[0] > self.yv[-1]:
            self.yv = self.yv[::-1]
            self.u, self.v = self.u[:, ::-1, :], self.v[:, ::-1, :]
        # MODEL.md §17: a CF grid mapping places lon/lat on the projected axes.
        self.crs = None
        gm_name = getattr(u, "grid_mapping", None)
        if not self.geographic and gm_name:
            gm = nc[gm_name.split(":")[0].strip()]
            attrs = {k: gm.getncattr(k) for k in gm.ncattrs()}
            figure = any(k in attrs for k in ("earth_radius", "semi_major_axis"))
            proj4 = next((attrs[k] for k in ("proj4", "proj4_string", "proj4text") if k in attrs), None)
            if not figure and proj4:
                self.crs = CRS.from_proj4(proj4)
            else:
                cf = {k: v for k, v in attrs.items() if not k.startswith("proj4")}
                self.crs = CRS.from_cf(cf)
            self.fwd = Transformer.from_crs(self.crs.geodetic_crs, self.crs, always_xy=True)
            self.inv = Transformer.from_crs(self.crs, self.crs.geodetic_crs, always_xy=True)
            if self.origin is not None and "origin_xy" not in dom:
                self.origin_xy = list(self.fwd.transform(*self.origin))
            sn = getattr(u, "standard_name", "")
            if sn.startswith("eastward_"):
                # pyproj's meridian convergence is the angle from north to the grid's +Y,
                # clockwise: north is that far counter-clockwise of +Y.
                proj = Proj(self.crs)
                for j, yv in enumerate(self.yv):
                    for i, xv in enumerate(self.xv):
                        lon, lat = self.inv.transform(xv * self.metres, yv * self.metres)
                        a = -math.radians(proj.get_factors(lon, lat).meridian_convergence)
                        e, n = self.u[:, j, i].copy(), self.v[:, j, i].copy()
                        self.u[:, j, i] = e * math.cos(a) + n * math.sin(a)
                        self.v[:, j, i] = -e * math.sin(a) + n * math.cos(a)
        self.land = np.isnan(self.u).any(axis=0) | np.isnan(self.v).any(axis=0)
        # Times, seconds after the mission's start.
        if len(dims) >= 3:
            tv = nc[dims[0]]
            unit, _, since = tv.units.partition(" since ")
            scale = {"seconds": 1, "minutes": 60, "hours": 3600, "days": 86400}[unit.strip()]
            ref = parse_date(since)
            abs_t = [ref + dt.timedelta(seconds=float(x) * scale) for x in tv[:]]
            start = scenario["mission"].get("start_time")
            t0 = parse_date(start) if start else abs_t[0]
            self.times = np.array([(a - t0).total_seconds() for a in abs_t])
        else:
            self.times = np.array([0.0])
        self.grid360 = bool(np.all(self.xv >= 0) and np.any(self.xv > 180))

    def to_cells(self, lonlat):
        """Cells of a lon/lat point: through the grid mapping where there is one, else
        MODEL.md §15's equirectangular about the origin."""
        if self.crs is not None:
            X, Y = self.fwd.transform(*lonlat)
            return (X - self.origin_xy[0]) / self.cell, (Y - self.origin_xy[1]) / self.cell
        lon, lat = lonlat
        lon0, lat0 = self.origin
        y = (lat - lat0) * math.pi / 180 * R / self.cell
        x = (lon - lon0) * math.pi / 180 * R * math.cos(math.radians(lat0)) / self.cell
        return x, y

    def axes_point(self, x, y):
        """The point (cells) in the file's axes."""
        if not self.geographic:
            # MODEL.md §17: cell (0, 0) lies at domain.origin_xy (metres) on the axes.
            x0, y0 = self.origin_xy
            return (x0 + x * self.cell) / self.metres, (y0 + y * self.cell) / self.metres
        lon0, lat0 = self.origin
        lat = lat0 + (y * self.cell / R) * 180 / math.pi
        lon = lon0 + (x * self.cell / (R * math.cos(math.radians(lat0)))) * 180 / math.pi
        if self.grid360 and lon < 0:
            lon += 360
        elif not self.grid360 and np.any(self.xv < 0) and lon > 180:
            lon -= 360
        return lon, lat

    @staticmethod
    def locate(axis, x):
        i = int(np.searchsorted(axis, x, side="right"))
        i = min(max(i, 1), len(axis) - 1) - 1
        return i, (x - axis[i]) / (axis[i + 1] - axis[i])

    def sample(self, x, y, t):
        x = min(max(x, 0.0), self.width)
        y = min(max(y, 0.0), self.height)
        gx, gy = self.axes_point(x, y)
        i, fx = self.locate(self.xv, gx)
        j, fy = self.locate(self.yv, gy)
        if self.land[j, i] or self.land[j, i + 1] or self.land[j + 1, i] or self.land[j + 1, i + 1]:
            return None
        return blend(self.times, self.u, self.v, i, fx, j, fy, t)


class CurviGrid:
    """MODEL.md §17's curvilinear grids and ROMS/CROCO C-grids, by another route: every
    quadrilateral is tested (a vectorised bounding-box filter, then Newton's method on the
    bilinear map, not the quadratic formula), C-grid values averaged with numpy slicing."""

    def __init__(self, scenario, nc, u, v):
        g = scenario["current"]["grid"]
        dom = scenario["domain"]
        self.cell = dom.get("cell_size_m", 1000.0)
        self.width, self.height = dom["width"], dom["height"]
        cartesian = "x_rho" in nc.variables and int(np.asarray(nc["spherical"][...])) == 0
        depth = g.get("depth_index", 0)

        def take(var):
            a = np.ma.filled(np.ma.masked_invalid(var[:]).astype(np.float64), np.nan)
            if a.ndim == 4:
                # s-levels count from the bottom; depth_index from the surface.
                level = a.shape[1] - 1 - depth if var.dimensions[1].startswith("s_") else depth
                a = a[:, level]
            return a * (0.01 if var.units in ("cm s-1", "cm/s") else 1.0)

        ua, va = take(u), take(v)
        if ua.shape == va.shape:
            self.u, self.v = ua, va
            lon_name = [n for n in u.coordinates.split() if "lon" in n][0]
            lat_name = [n for n in u.coordinates.split() if "lat" in n][0]
            lon, lat = nc[lon_name][:], nc[lat_name][:]
        else:
            lon, lat = (nc["x_rho"][:], nc["y_rho"][:]) if cartesian else (nc["lon_rho"][:], nc["lat_rho"][:])
            ny, nx = lon.shape
            uu = np.full((ua.shape[0], ny, nx), np.nan)
            vv = np.full((ua.shape[0], ny, nx), np.nan)
            uu[:, 1:-1, 1:-1] = 0.5 * (ua[:, 1:-1, :-1] + ua[:, 1:-1, 1:])
            vv[:, 1:-1, 1:-1] = 0.5 * (va[:, :-1, 1:-1] + va[:, 1:, 1:-1])
            mask = np.asarray(nc["mask_rho"][:]) == 0
            uu[:, mask] = np.nan
            vv[:, mask] = np.nan
            ang = np.asarray(nc["angle"][:], dtype=np.float64)
            self.u = uu * np.cos(ang) - vv * np.sin(ang)
            self.v = uu * np.sin(ang) + vv * np.cos(ang)
        lon = np.asarray(lon, dtype=np.float64)
        lat = np.asarray(lat, dtype=np.float64)
        if cartesian:
            # Metres from domain.origin_xy (MODEL.md §17).
            x0, y0 = dom.get("origin_xy", [0.0, 0.0])
            self.X = (lon - x0) / self.cell
            self.Y = (lat - y0) / self.cell
        else:
            # MODEL.md §15's equirectangular about the origin, node by node.
            lon0, lat0 = dom["origin_lonlat"]
            self.X = ((lon - lon0 + 540.0) % 360.0 - 180.0) * math.pi / 180 * R * math.cos(math.radians(lat0)) / self.cell
            self.Y = (lat - lat0) * math.pi / 180 * R / self.cell
        self.land = np.isnan(self.u).any(axis=0) | np.isnan(self.v).any(axis=0)
        ny, nx = self.X.shape
        c = [self.X[:-1, :-1], self.X[:-1, 1:], self.X[1:, :-1], self.X[1:, 1:]]
        d = [self.Y[:-1, :-1], self.Y[:-1, 1:], self.Y[1:, :-1], self.Y[1:, 1:]]
        self.lo = (np.minimum.reduce(c), np.minimum.reduce(d))
        self.hi = (np.maximum.reduce(c), np.maximum.reduce(d))
        tv = nc[u.dimensions[0]]
        unit, _, since = tv.units.partition(" since ")
        scale = {"second": 1, "seconds": 1, "hours": 3600}[unit.strip()]
        start = scenario["mission"].get("start_time")
        if since:
            ref = parse_date(since)
            abs_t = [ref + dt.timedelta(seconds=float(x) * scale) for x in tv[:]]
            t0 = parse_date(start) if start else abs_t[0]
            self.times = np.array([(a - t0).total_seconds() for a in abs_t])
        else:
            raw = np.asarray(tv[:], dtype=np.float64) * scale
            self.times = raw - (float(start) if start is not None else raw[0])

    def quad(self, x, y):
        """(i, fx, j, fy) of the lowest-index quadrilateral holding (x, y)."""
        tol = 1e-9
        js, is_ = np.nonzero((self.lo[0] <= x + 1e-7) & (self.hi[0] >= x - 1e-7)
                             & (self.lo[1] <= y + 1e-7) & (self.hi[1] >= y - 1e-7))
        for j, i in sorted(zip(js.tolist(), is_.tolist())):
            P = [(self.X[j, i], self.Y[j, i]), (self.X[j, i + 1], self.Y[j, i + 1]),
                 (self.X[j + 1, i], self.Y[j + 1, i]), (self.X[j + 1, i + 1], self.Y[j + 1, i + 1])]
            fx = fy = 0.5
            for _ in range(50):
                px = (1 - fx) * (1 - fy) * P[0][0] + fx * (1 - fy) * P[1][0] + (1 - fx) * fy * P[2][0] + fx * fy * P[3][0]
                py = (1 - fx) * (1 - fy) * P[0][1] + fx * (1 - fy) * P[1][1] + (1 - fx) * fy * P[2][1] + fx * fy * P[3][1]
                a = (1 - fy) * (P[1][0] - P[0][0]) + fy * (P[3][0] - P[2][0])
                b = (1 - fx) * (P[2][0] - P[0][0]) + fx * (P[3][0] - P[1][0])
                c = (1 - fy) * (P[1][1] - P[0][1]) + fy * (P[3][1] - P[2][1])
                e = (1 - fx) * (P[2][1] - P[0][1]) + fx * (P[3][1] - P[1][1])
                det = a * e - b * c
                rx, ry = x - px, y - py
                dfx, dfy = (e * rx - b * ry) / det, (a * ry - c * rx) / det
                fx, fy = fx + dfx, fy + dfy
                if abs(dfx) + abs(dfy) < 1e-15:
                    break
            if -tol <= fx <= 1 + tol and -tol <= fy <= 1 + tol:
                return i, min(max(fx, 0.0), 1.0), j, min(max(fy, 0.0), 1.0)
        return None

    def sample(self, x, y, t):
        x = min(max(x, 0.0), self.width)
        y = min(max(y, 0.0), self.height)
        q = self.quad(x, y)
        if q is None:
            return None
        i, fx, j, fy = q
        if self.land[j, i] or self.land[j, i + 1] or self.land[j + 1, i] or self.land[j + 1, i + 1]:
            return None
        return blend(self.times, self.u, self.v, i, fx, j, fy, t)


def lamb(scenario, x, y):
    cur = scenario.get("current", {})
    u, v = cur.get("background_mps", [0.0, 0.0])
    for vx in cur.get("vortices", []):
        dx, dy = x - vx["center"][0], y - vx["center"][1]
        r2 = dx * dx + dy * dy
        if r2 < 1e-12:
            continue
        f = vx["strength"] / (2 * math.pi * r2) * (1 - math.exp(-r2 / vx["radius"] ** 2))
        u += -f * dy
        v += f * dx
    return u, v


def basis(i, k, t, knots):
    """Cox-de Boor recursion, with the last interval closed at t = 1."""
    if k == 0:
        lo, hi = knots[i], knots[i + 1]
        if lo <= t < hi or (t == 1.0 and hi == 1.0 and lo < hi):
            return 1.0
        return 0.0
    out = 0.0
    if knots[i + k] != knots[i]:
        out += (t - knots[i]) / (knots[i + k] - knots[i]) * basis(i, k - 1, t, knots)
    if knots[i + k + 1] != knots[i + 1]:
        out += (knots[i + k + 1] - t) / (knots[i + k + 1] - knots[i + 1]) * basis(i + 1, k - 1, t, knots)
    return out


def spline_points(polygon, degree, samples):
    n = len(polygon) - 1
    k = min(degree, n)
    interior = [j / (n - k + 1) for j in range(1, n - k + 1)]
    knots = [0.0] * (k + 1) + interior + [1.0] * (k + 1)
    pts = []
    for s in range(samples + 2):
        t = s / (samples + 1)
        if s == 0:
            pts.append(polygon[0])
            continue
        if s == samples + 1:
            pts.append(polygon[-1])
            continue
        x = y = 0.0
        for i, p in enumerate(polygon):
            b = basis(i, k, t, knots)
            if b:
                x += b * p[0]
                y += b * p[1]
        pts.append((x, y))
    return pts


def start_goal(scenario, grid, key):
    m = scenario["mission"]
    if key in m:
        return tuple(m[key])
    return grid.to_cells(m[key + "_lonlat"])


def centre(grid, o):
    return tuple(o["center"]) if "center" in o else grid.to_cells(o["center_lonlat"])


def evaluate(scenario, grid, cps):
    s, d = start_goal(scenario, grid, "start"), start_goal(scenario, grid, "goal")
    path = scenario["path"]
    pts = spline_points([s] + [tuple(c) for c in cps] + [d], path.get("degree", 3), path["knots"])
    cell = scenario["domain"].get("cell_size_m", 1000.0)
    V = scenario["vehicle"]["speed_mps"]
    land = False
    for a, b in zip(pts, pts[1:]):
        if grid.sample((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, 0.0) is None:
            land = True
    taus = [0.0]
    infeasible = False

    def seconds(a, b, t):
        """Segment a -> b entered at t: its duration with the current at its midpoint at
        time t (MODEL.md §4), or None where it cannot be crossed."""
        mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
        g = grid.sample(mx, my, t)
        if g is None:
            return None
        cu, cv = lamb(scenario, mx, my)
        cu, cv = cu + g[0], cv + g[1]
        dx, dy = b[0] - a[0], b[1] - a[1]
        L = math.hypot(dx, dy)
        if L <= 0:
            return 0.0
        ux, uy = dx / L, dy / L
        cpar = cu * ux + cv * uy
        cperp = cu * uy - cv * ux
        disc = V * V - cperp * cperp
        if disc < 0:
            return None
        gs = cpar + math.sqrt(disc)
        if gs <= 1e-9:
            return None
        return L * cell / gs

    for a, b in zip(pts, pts[1:]):
        # MODEL.md §15: one predictor step, so the current is the one at the time the
        # vehicle passes the midpoint.
        first = seconds(a, b, taus[-1])
        if first is None:
            infeasible = True
            break
        t = seconds(a, b, taus[-1] + first / 2)
        if t is None:
            infeasible = True
            break
        taus.append(taus[-1] + t)
    if land or infeasible:
        reason = "land" if land else "current_too_strong"
        return {"cost_s": None, "feasible": False, "reason": reason, "travel_time_s": None}
    w, h = scenario["domain"]["width"], scenario["domain"]["height"]
    reason = None
    if any(not (0 <= p[0] <= w and 0 <= p[1] <= h) for p in pts):
        reason = "out_of_domain"
    else:
        for o in scenario.get("obstacles", []):
            vel = o.get("velocity_mps", [0.0, 0.0])
            c = centre(grid, o)
            for p, t in zip(pts, taus):
                cx = c[0] + vel[0] / cell * t
                cy = c[1] + vel[1] / cell * t
                r = 2 * o["sigma"] + o.get("growth_mps", 0.0) / cell * t
                if (p[0] - cx) ** 2 + (p[1] - cy) ** 2 <= r * r:
                    reason = "collision"
                    break
            if reason:
                break
    T = taus[-1]
    return {"cost_s": T if reason is None else None, "feasible": reason is None,
            "reason": reason, "travel_time_s": T}


def load_grid(scenario, folder):
    """A rectilinear grid where u and v share dimensions with 1-D coordinates that place
    nodes; else curvilinear (a C-grid where they differ), as MODEL.md §17 reads them."""
    g = scenario["current"]["grid"]
    nc = Dataset(os.path.join(folder, g["file"]))
    un, vn = velocity_names(nc, g)

    def places(dim):
        # A 1-D variable of the dimension's name places nodes unless it is a grid index
        # (CROCO's xi_rho, eta_rho, ...: standard_name x_grid_index, no units).
        if dim not in nc.variables or nc[dim].ndim != 1:
            return False
        var = nc[dim]
        if "grid_index" in getattr(var, "standard_name", ""):
            return False
        return bool(getattr(var, "units", "").strip()) or dim.lower() in ("lon", "longitude", "lat", "latitude")

    uh, vh = nc[un].dimensions[-2:], nc[vn].dimensions[-2:]
    if uh == vh and all(places(d) for d in uh):
        return Grid(scenario, folder)
    grid = CurviGrid(scenario, nc, nc[un], nc[vn])
    grid.to_cells = lambda q: (_ for _ in ()).throw(SystemExit("lon/lat on a curvilinear grid"))
    return grid


def main():
    scenario_path = sys.argv[1]
    stem = scenario_path[: -len(".toml")]
    scenario = tomllib.load(open(scenario_path, "rb"))
    grid = load_grid(scenario, os.path.dirname(os.path.abspath(scenario_path)))
    if len(sys.argv) > 2:
        paths = json.load(open(sys.argv[2]))["paths"]
    else:
        rng = random.Random(7)
        s, d = start_goal(scenario, grid, "start"), start_goal(scenario, grid, "goal")
        m = scenario["path"]["control_points"]
        w, h = scenario["domain"]["width"], scenario["domain"]["height"]
        paths = []
        for k in range(32):
            # Near the straight line, spread growing with k: feasible and failing paths.
            spread = 0.02 + 0.5 * k / 32
            path = []
            for j in range(1, m + 1):
                f = j / (m + 1)
                x = s[0] + f * (d[0] - s[0]) + rng.uniform(-1, 1) * spread * w
                y = s[1] + f * (d[1] - s[1]) + rng.uniform(-1, 1) * spread * h
                path.append([x, y])
            paths.append(path)
        with open(stem + ".paths.json", "w") as f:
            json.dump({"paths": paths}, f, indent=1)
    results = [evaluate(scenario, grid, p) for p in paths]
    with open(stem + ".expected.json", "w") as f:
        json.dump({"results": results}, f, indent=1)


if __name__ == "__main__":
    main()
