#!/usr/bin/env python3
"""pyproj's answer for the grid mappings the tests build: the reference `model::mapping`
is compared with (MODEL.md §17: within 1e-3 m and 1e-8 degrees).

    pip install pyproj
    python3 scripts/proj_reference.py < cases.json

Each case on standard input is `{"cf": {attributes}, "lonlat": [[lon, lat], ...],
"xy": [[X, Y], ...]}` (or `"proj": "+proj=..."` instead of `"cf"`). The CF attributes go
through pyproj's own `CRS.from_cf`, not our translation, so the test checks both the table
of CF names and the projection formulas. Prints, per case, `{"xy": forward(lonlat),
"lonlat": inverse(xy)}` as JSON.
"""

import json
import sys

from pyproj import CRS, Transformer


def main():
    out = []
    for case in json.load(sys.stdin):
        crs = CRS.from_cf(case["cf"]) if "cf" in case else CRS.from_proj4(case["proj"])
        geo = crs.geodetic_crs
        fwd = Transformer.from_crs(geo, crs, always_xy=True)
        inv = Transformer.from_crs(crs, geo, always_xy=True)
        xy = [list(fwd.transform(lon, lat, errcheck=True)) for lon, lat in case["lonlat"]]
        ll = [list(inv.transform(x, y, errcheck=True)) for x, y in case["xy"]]
        out.append({"xy": xy, "lonlat": ll})
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
