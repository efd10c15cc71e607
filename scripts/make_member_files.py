"""Writes tests/data/ensemble/layouts: three-member ensembles (MODEL.md §20) of four fixtures of
tests/data/grids, one per reader layout (geographic CMEMS, projected LCC with a grid
mapping, curvilinear NEMO, CROCO's C-grid) and a 3-D z-level one, each twice: as one file whose velocity
variables have a member dimension at a different position in each layout, and as one file
per member. Member k is the fixture with its velocities' stored values times FACTORS[k]
(rounded to the stored type; land's fill values kept), so both forms hold the same numbers
and must give the same times. Run from the repository root:
python3 scripts/make_member_files.py
"""
import numpy as np
import netCDF4

SRC = "tests/data/grids"
OUT = "tests/data/ensemble/layouts"
FACTORS = [1.0, 0.7, 1.3]
# (fixture, velocity names, member dimension's name, its position, standard_name coordinate)
CASES = [
    ("cmems", ("uo", "vo"), "ens", 0, True),
    ("lcc-east", ("u_eastward", "v_northward"), "member", 1, False),
    ("curvilinear", ("uo", "vo"), "number", 3, False),
    ("croco", ("u", "v"), "ensemble_member", 2, False),
    # A 3-D z-level forecast (MODEL.md §19): the member dimension between time and depth.
    ("zlevel-tide", ("u", "v"), "realization", 1, False),
]


def scaled(var, raw, f):
    """The stored values of `var` times `f`, fill values kept."""
    fill = getattr(var, "_FillValue", None)
    out = raw.astype(np.float64) * f
    if np.issubdtype(raw.dtype, np.integer):
        info = np.iinfo(raw.dtype)
        out = np.clip(np.rint(out), info.min + 1, info.max - 1)
    out = out.astype(raw.dtype)
    if fill is not None:
        out[raw == fill] = fill
    return out


def copy(src, dst, velocities, members, dim, pos, coordinate):
    """`src` into `dst`: every variable as it is but the velocities, which get `members`
    (a list of factors) along `dim` at `pos` where `dim` is given, else the one factor."""
    s = netCDF4.Dataset(src)
    s.set_auto_maskandscale(False)
    d = netCDF4.Dataset(dst, "w", format="NETCDF4_CLASSIC")
    d.set_auto_maskandscale(False)
    for name, dm in s.dimensions.items():
        d.createDimension(name, None if dm.isunlimited() else len(dm))
    if dim is not None:
        d.createDimension(dim, len(members))
        if coordinate:
            c = d.createVariable(dim, "i4", (dim,))
            c.standard_name = "realization"
            c[:] = np.arange(len(members))
    for name, v in s.variables.items():
        attrs = {a: v.getncattr(a) for a in v.ncattrs()}
        fill = attrs.pop("_FillValue", None)
        raw = v[...]
        dims = list(v.dimensions)
        if name in velocities:
            stack = [scaled(v, raw, f) for f in members]
            if dim is not None:
                dims.insert(pos, dim)
                raw = np.stack(stack, axis=pos)
            else:
                raw = stack[0]
        out = d.createVariable(name, v.dtype, tuple(dims), fill_value=fill)
        # Stored values as they are (a new variable would pack them by its scale_factor).
        out.set_auto_maskandscale(False)
        out.setncatts(attrs)
        out[...] = raw
    d.setncatts({a: s.getncattr(a) for a in s.ncattrs()})
    d.close()
    s.close()


for fixture, velocities, dim, pos, coordinate in CASES:
    src = f"{SRC}/{fixture}.nc"
    copy(src, f"{OUT}/{fixture}-members.nc", velocities, FACTORS, dim, pos, coordinate)
    for k, f in enumerate(FACTORS):
        copy(src, f"{OUT}/{fixture}-{k}.nc", velocities, [f], None, 0, False)
