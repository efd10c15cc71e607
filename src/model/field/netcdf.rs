//! Reading a gridded current from NetCDF (classic or NetCDF-4/HDF5) into a [`Grid`] in the
//! domain's frame, by the rules of MODEL.md §15: which variables, which axes, how values
//! are unpacked and masked, which units, which times.
//!
//! Only the window of nodes that covers the domain is read and kept, so a basin-wide forecast costs what the domain needs.
//! Every failure is a [`GridError`] naming the scenario key or the NetCDF variable at fault;
//! the reader crate is also guarded against panics on hostile files.

use std::path::{Path, PathBuf};

use netcdf_reader::{NcFile, NcSliceInfo, NcSliceInfoElem, NcType, NcVariable};

use super::cftime::{self, Epoch};
use super::grid::{FramesRead, Grid, GridOrigin};
use crate::model::geo::Projection;
use crate::model::mapping::{CfValue, Defined, Mapping};

/// A grid that cannot be used: the scenario key (or `variable `uo``) and what is wrong.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{key}: {message}")]
pub struct GridError {
    pub key: String,
    pub message: String,
}

pub(super) fn err(key: impl Into<String>, message: impl Into<String>) -> GridError {
    GridError {
        key: key.into(),
        message: message.into(),
    }
}

/// What a scenario asks of its grid (MODEL.md §15), in the scenario's units.
#[derive(Debug, Clone)]
pub struct GridRequest {
    /// One file, or a forecast in several read as one time series in this order (§17).
    pub files: Vec<PathBuf>,
    pub u: Option<String>,
    pub v: Option<String>,
    pub depth_index: usize,
    /// `domain.origin_lonlat`.
    pub origin_lonlat: Option<[f64; 2]>,
    /// `domain.origin_xy`: where cell (0, 0) lies on a projected grid's axes, metres.
    pub origin_xy: Option<[f64; 2]>,
    pub cell_size_m: f64,
    /// Domain width and height, cells.
    pub extent: [f64; 2],
    /// `mission.start_time`, parsed.
    pub start_time: Option<StartTime>,
    /// Frames after the first one past this bound are not read; `None` reads to the last.
    pub arrival_bound: Option<ArrivalBound>,
    /// The member read from a file with a member dimension (MODEL.md §20); `None`: the
    /// first.
    pub member: Option<usize>,
}

/// A bound on every arrival a plan can time (MODEL.md §17: read the frames from the start
/// to a bound on the arrival). A path of ground length at most `length_m` moves at least
/// `speed_mps - c` over the ground where no current is faster than `c` (the slowest headway
/// of MODEL.md §4), and the current between frames is a convex combination of theirs; so once
/// a frame lies `length_m / (speed_mps - c)` after the start, `c` the fastest node of the
/// frames up to it, no such path is timed past it, and the frames after it are never used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrivalBound {
    pub length_m: f64,
    pub speed_mps: f64,
}

/// Which frames of a series to keep, reading them one by one with `read` (which returns the
/// frame's fastest node, m/s): from the last at or before the start (`times_s` are relative
/// to it; earlier frames are never used) through the first past `bound`, or to the last.
pub(crate) fn frame_span(
    times_s: &[f64],
    bound: Option<ArrivalBound>,
    mut read: impl FnMut(usize) -> Result<f64, GridError>,
) -> Result<std::ops::Range<usize>, GridError> {
    let first = times_s.partition_point(|&t| t <= 0.0).saturating_sub(1);
    let mut peak: f64 = 0.0;
    for (k, &t) in times_s.iter().enumerate().skip(first) {
        peak = peak.max(read(k)?);
        if let Some(b) = bound
            && peak < b.speed_mps
            && t >= b.length_m / (b.speed_mps - peak)
        {
            return Ok(first..k + 1);
        }
    }
    Ok(first..times_s.len())
}

/// A digest as the lowercase hex that results record.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The fastest node of `u`, `v` (m/s), land (NaN) left out.
pub(crate) fn peak_speed(u: &[f64], v: &[f64]) -> f64 {
    u.iter()
        .zip(v)
        .filter(|(a, b)| !a.is_nan() && !b.is_nan())
        .map(|(a, b)| a.hypot(*b))
        .fold(0.0, f64::max)
}

/// `mission.start_time` as a scenario gives it: a date, or seconds on a time axis that has no
/// date (MODEL.md §17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StartTime {
    Date(Epoch),
    Seconds(f64),
}

/// Values beyond this many per variable are refused: a typo in a window, or a hostile header.
const MAX_VALUES: u64 = 64 << 20;

/// Runs `f`, catching a panic of the reader (on a malformed file) without the panic hook's
/// message, which would read as a crash of ours.
fn quietly<T>(f: impl FnOnce() -> T) -> std::thread::Result<T> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    out
}

/// Opens the file, mapped rather than read whole (a forecast file may be gigabytes; only the
/// window's pages are touched), catching a panic of the reader on a malformed one. `hash`, if
/// given, is fed the file's bytes, streamed.
pub(super) fn open(path: &Path, hash: Option<&mut sha2::Sha256>) -> Result<NcFile, GridError> {
    let key = "current.grid.file";
    let cannot = |e: std::io::Error| err(key, format!("cannot read `{}`: {e}", path.display()));
    let mut f = std::fs::File::open(path).map_err(cannot)?;
    if let Some(h) = hash {
        let mut buf = vec![0u8; 1 << 20];
        loop {
            let n = std::io::Read::read(&mut f, &mut buf).map_err(cannot)?;
            if n == 0 {
                break;
            }
            sha2::Digest::update(h, &buf[..n]);
        }
    }
    let owned = path.to_owned();
    let opened = quietly(move || NcFile::open(&owned));
    match opened {
        Ok(Ok(f)) => Ok(f),
        Ok(Err(e)) => Err(err(
            key,
            format!("`{}` is not a readable NetCDF file: {e}", path.display()),
        )),
        Err(_) => Err(err(
            key,
            format!(
                "`{}` is malformed (the NetCDF reader gave up)",
                path.display()
            ),
        )),
    }
}

/// Runs a read, turning a panic of the reader into an error about the variable.
pub(super) fn guarded<T>(
    what: &str,
    f: impl FnOnce() -> Result<T, netcdf_reader::Error>,
) -> Result<T, GridError> {
    match quietly(f) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(err(
            format!("variable `{what}`"),
            format!("cannot be read: {e}"),
        )),
        Err(_) => Err(err(
            format!("variable `{what}`"),
            "cannot be read: the file is malformed",
        )),
    }
}

pub(super) fn attr_str(v: &NcVariable, name: &str) -> Option<String> {
    v.attribute(name)
        .and_then(|a| a.value.as_string())
        .map(|s| s.trim().to_owned())
}

pub(super) fn attr_f64(v: &NcVariable, name: &str) -> Option<f64> {
    v.attribute(name).and_then(|a| a.value.as_f64())
}

fn attr_f64s(v: &NcVariable, name: &str) -> Option<Vec<f64>> {
    v.attribute(name).and_then(|a| a.value.as_f64_vec())
}

/// The standard names of a first velocity component: true east, then the grid's own X
/// (CF's name, and the one MET Norway writes).
const EAST_NAMES: [&str; 3] = [
    "eastward_sea_water_velocity",
    "sea_water_x_velocity",
    "x_sea_water_velocity",
];
const NORTH_NAMES: [&str; 3] = [
    "northward_sea_water_velocity",
    "sea_water_y_velocity",
    "y_sea_water_velocity",
];

/// Whether a velocity variable says it points east or north (MODEL.md §17): only those are
/// turned onto a projected grid's axes; grid-relative and unnamed components are taken as
/// along the axes.
pub(super) fn is_geographic_component(var: &NcVariable) -> bool {
    attr_str(var, "standard_name")
        .is_some_and(|s| s.starts_with("eastward_") || s.starts_with("northward_"))
}

/// The CF grid mapping the velocity variable names (MODEL.md §17), where it names one.
pub(super) fn grid_mapping(file: &NcFile, var: &NcVariable) -> Result<Option<Defined>, GridError> {
    let Some(given) = attr_str(var, "grid_mapping") else {
        return Ok(None);
    };
    // CF 1.7's extended form `crs: x y` names the variable before the colon.
    let name = given.split(':').next().unwrap_or("").trim().to_owned();
    let gm = file.variable(&name).map_err(|_| {
        err(
            format!("variable `{}`", var.name()),
            format!("its grid_mapping names `{name}`, which is not a variable of the file"),
        )
    })?;
    let attr = |k: &str| {
        gm.attribute(k).map(|a| match a.value.as_string() {
            Some(s) => CfValue::Text(s.trim().to_owned()),
            None => CfValue::Numbers(a.value.as_f64_vec().unwrap_or_default()),
        })
    };
    Mapping::from_cf(&attr).map(Some).map_err(|e| {
        err(
            format!("variable `{name}`"),
            format!("attribute `{}`: {}", e.attribute, e.message),
        )
    })
}

/// The velocity variables: as named, else by `standard_name`, else by the usual names.
pub(super) fn velocity_names(
    file: &NcFile,
    u: Option<&str>,
    v: Option<&str>,
) -> Result<(String, String), GridError> {
    let vars = file
        .variables()
        .map_err(|e| err("current.grid.file", e.to_string()))?;
    let has = |n: &str| vars.iter().any(|x| x.name() == n);
    let by_standard = |sns: &[&str]| {
        sns.iter().find_map(|sn| {
            vars.iter()
                .find(|x| attr_str(x, "standard_name").as_deref() == Some(*sn))
                .map(|x| x.name().to_owned())
        })
    };
    let pick = |given: Option<&str>, key: &str, sn: &[&str], names: [&str; 3]| {
        if let Some(g) = given {
            return if has(g) {
                Ok(g.to_owned())
            } else {
                Err(err(key, format!("the file has no variable `{g}`")))
            };
        }
        by_standard(sn)
            .or_else(|| names.iter().find(|n| has(n)).map(|n| (*n).to_owned()))
            .ok_or_else(|| {
                err(
                    key,
                    format!(
                        "no variable with standard_name {} nor one named {} in the file; \
                         name it with `{key}`",
                        sn.join(" or "),
                        names.join(", ")
                    ),
                )
            })
    };
    Ok((
        pick(u, "current.grid.u", &EAST_NAMES, ["uo", "water_u", "u"])?,
        pick(v, "current.grid.v", &NORTH_NAMES, ["vo", "water_v", "v"])?,
    ))
}

/// A spatial axis as the file writes it.
struct Axis {
    name: String,
    units: String,
    values: Vec<f64>,
    /// `None` for degrees; metres per unit for a projected axis.
    metres: Option<f64>,
}

fn read_axis(file: &NcFile, dim: &str, lon_like: bool) -> Result<Axis, GridError> {
    let key = format!("variable `{dim}`");
    let var = file.variable(dim).map_err(|_| {
        err(
            key.clone(),
            "the dimension has no coordinate variable of the same name",
        )
    })?;
    let units = attr_str(var, "units").unwrap_or_default();
    let lower = dim.to_ascii_lowercase();
    let names: &[&str] = if lon_like {
        &["lon", "longitude"]
    } else {
        &["lat", "latitude"]
    };
    let degrees = if lon_like {
        "degrees_east"
    } else {
        "degrees_north"
    };
    let metres = match units.as_str() {
        u if is_degrees(u, lon_like) => None,
        "m" | "metre" | "meter" | "metres" | "meters" => Some(1.0),
        "km" | "kilometre" | "kilometer" => Some(1000.0),
        "" | "degrees" | "degree" if names.contains(&lower.as_str()) => None,
        other => {
            return Err(err(
                key,
                format!(
                    "units `{other}` are neither {degrees} (or CF's other spellings of it) nor \
                     m, metre, meter or km"
                ),
            ));
        }
    };
    let values: Vec<f64> = guarded(dim, || file.read_variable_as_f64(dim))?
        .iter()
        .copied()
        .collect();
    if values.len() < 2 {
        return Err(err(key, "the axis needs at least 2 nodes"));
    }
    if values.iter().any(|x| !x.is_finite()) {
        return Err(err(key, "the axis has a value that is not a finite number"));
    }
    let up = values.windows(2).all(|w| w[1] > w[0]);
    let down = values.windows(2).all(|w| w[1] < w[0]);
    if !up && !down {
        return Err(err(key, "the axis is not strictly monotonic"));
    }
    Ok(Axis {
        name: dim.to_owned(),
        units,
        values,
        metres,
    })
}

/// Whether `units` is one of CF's spellings of degrees east (`lon_like`) or north:
/// `degrees_east`, `degree_east`, `degree_E`, `degrees_E`, `degreeE`, `degreesE`.
fn is_degrees(units: &str, lon_like: bool) -> bool {
    let side = if lon_like {
        ["east", "E"]
    } else {
        ["north", "N"]
    };
    ["degrees", "degree"].iter().any(|d| {
        side.iter()
            .any(|s| units == format!("{d}_{s}") || (s.len() == 1 && units == format!("{d}{s}")))
    })
}

/// The axis in cells, in increasing order, and whether it was reversed.
fn to_cells(values: &[f64], f: impl Fn(f64) -> f64) -> (Vec<f64>, bool) {
    let mut c: Vec<f64> = values.iter().map(|&x| f(x)).collect();
    let reversed = c[0] > c[c.len() - 1];
    if reversed {
        c.reverse();
    }
    (c, reversed)
}

/// The node window `[lo, hi]` of an increasing axis that covers `[0, extent]` (points are
/// clamped to the domain, so no node beyond it is ever used); `None` when the axis does not
/// cover it.
fn window(axis: &[f64], extent: f64) -> Option<(usize, usize)> {
    if axis[0] > 0.0 || axis[axis.len() - 1] < extent {
        return None;
    }
    let lo = axis.partition_point(|&a| a <= 0.0).saturating_sub(1);
    let hi = axis.partition_point(|&a| a < extent).min(axis.len() - 1);
    Some((lo, hi.max(lo + 1)))
}

/// Everything `grid-info` reports about a file.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GridInfo {
    pub file: String,
    pub format: String,
    pub variables: Vec<String>,
    pub u: String,
    pub v: String,
    pub dimensions: Vec<String>,
    pub x_axis: String,
    pub y_axis: String,
    /// The axes' `units` as the file writes them.
    pub axis_units: [String; 2],
    pub geographic: bool,
    /// `rectilinear geographic`, `projected with a grid mapping` or `projected`, or
    /// curvilinear / C-grid.
    pub layout: String,
    /// Whether the nodes are 2-D (curvilinear or a C-grid): the ranges are then of their
    /// coordinates, not of axes.
    pub curvilinear: bool,
    /// The CF grid mapping: what defined it and its PROJ definition.
    pub mapping: Option<[String; 2]>,
    /// Which way the components point, and what the reader does with them.
    pub components: String,
    pub x_range: [f64; 2],
    pub y_range: [f64; 2],
    pub nodes: [usize; 2],
    pub depth_levels: Option<usize>,
    /// An ensemble's member dimension (MODEL.md §20) and its count; the rest describes
    /// the first member.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub members: Option<(String, usize)>,
    pub frames: usize,
    pub time_range: Option<[String; 2]>,
    /// Of the nodes at the chosen depth.
    pub land_fraction: f64,
    pub peak_speed_mps: f64,
    /// `[[lon_min, lon_max], [lat_min, lat_max]]` of the grid, where its nodes have lon/lat
    /// (geographic, or through a grid mapping).
    pub lonlat_extent: Option<[[f64; 2]; 2]>,
    /// A few nodes at sea, `[lon, lat]` (none without lon/lat): near the grid's centre and a
    /// quarter and three quarters along its diagonal, for `start_lonlat` / `goal_lonlat`.
    pub sea_lonlat: Vec<[f64; 2]>,
}

/// Up to three nodes at sea of an `nx x ny` lattice (`land` by node, `[j][i]`): the nearest
/// to its centre and to a quarter and three quarters along its diagonal, distinct. A node
/// counts when it and its eight neighbours are water, so that every cell it touches has a
/// current (MODEL.md §15) and a point rounded near it is still at sea.
pub(super) fn sea_nodes(land: &[bool], nx: usize, ny: usize) -> Vec<(usize, usize)> {
    let water: Vec<bool> = land.iter().map(|l| !l).collect();
    let open = |k: usize| super::grid::surrounded(&water, nx, ny, k % nx, k / nx);
    let mut out: Vec<(usize, usize)> = Vec::new();
    for f in [0.5, 0.25, 0.75] {
        let (ti, tj) = (f * (nx - 1) as f64, f * (ny - 1) as f64);
        let best = (0..nx * ny)
            .filter(|&k| open(k) && !out.contains(&(k % nx, k / nx)))
            .min_by(|&a, &b| {
                let d = |k: usize| ((k % nx) as f64 - ti).hypot((k / nx) as f64 - tj);
                d(a).total_cmp(&d(b))
            });
        if let Some(k) = best {
            out.push((k % nx, k / nx));
        }
    }
    out
}

/// Raw values of `name` at one depth, every frame, the node window `xw x yw`, as
/// `[frame][j][i]` in the file's index order.
#[derive(Default)]
pub(super) struct Values {
    pub(super) data: Vec<f64>,
    pub(super) frames: usize,
}

fn default_fill(t: &NcType) -> Option<f64> {
    Some(match t {
        NcType::Byte => -127.0,
        NcType::Short => -32767.0,
        NcType::Int => -2_147_483_647.0,
        NcType::Float => 9.969_21e36_f32 as f64,
        NcType::Double => 9.969_209_968_386_869e36,
        NcType::UByte => 255.0,
        NcType::UShort => 65535.0,
        NcType::UInt => 4_294_967_295.0,
        _ => return None,
    })
}

/// `value = raw * scale + offset`, NaN where the raw value is missing (MODEL.md §15).
pub(super) fn unpack(var: &NcVariable, raw: &mut [f64], units_factor: f64) {
    let fill = attr_f64(var, "_FillValue").or_else(|| default_fill(var.dtype()));
    let missing = attr_f64s(var, "missing_value").unwrap_or_default();
    let range = attr_f64s(var, "valid_range");
    let vmin = attr_f64(var, "valid_min").or(range.as_ref().and_then(|r| r.first().copied()));
    let vmax = attr_f64(var, "valid_max").or(range.as_ref().and_then(|r| r.get(1).copied()));
    let scale = attr_f64(var, "scale_factor").unwrap_or(1.0);
    let offset = attr_f64(var, "add_offset").unwrap_or(0.0);
    for x in raw {
        let r = *x;
        let gone = r.is_nan()
            || Some(r) == fill
            || missing.contains(&r)
            || vmin.is_some_and(|lo| r < lo)
            || vmax.is_some_and(|hi| r > hi);
        *x = if gone {
            f64::NAN
        } else {
            (r * scale + offset) * units_factor
        };
    }
}

pub(super) fn velocity_units(var: &NcVariable, key: &str) -> Result<f64, GridError> {
    let Some(units) = attr_str(var, "units") else {
        return Err(err(
            key,
            format!(
                "variable `{}` has no `units` attribute; expected m/s (m s-1, m/s, m.s-1, \
                 meter second-1, meters/second) or cm/s (cm s-1, cm/s): a speed without units \
                 is not guessed (add one, e.g. `ncatted -a units,{},c,c,'m s-1' FILE`)",
                var.name(),
                var.name()
            ),
        ));
    };
    match units.as_str() {
        "m s-1" | "m/s" | "m.s-1" | "meter second-1" | "meters/second" => Ok(1.0),
        "cm s-1" | "cm/s" => Ok(0.01),
        other => Err(err(
            key,
            format!(
                "variable `{}` has units `{other}`; expected m/s (m s-1, m/s, m.s-1, meter \
                 second-1, meters/second) or cm/s (cm s-1, cm/s)",
                var.name()
            ),
        )),
    }
}

/// The velocity variables' layout: dimension names and which index is time and depth,
/// an ensemble's member dimension (MODEL.md §20) set aside.
pub(super) struct Layout {
    /// The dimensions but the member's, in the file's order.
    pub(super) dims: Vec<String>,
    pub(super) shape: Vec<u64>,
    pub(super) time: Option<usize>,
    pub(super) depth: Option<usize>,
    /// The member dimension, where the file holds an ensemble, and the member read.
    pub(super) member: Option<MemberAxis>,
}

/// A velocity variable's member dimension (MODEL.md §20): a dimension whose coordinate
/// variable's `standard_name` is `realization`, or one named as in [`MEMBER_NAMES`], at
/// any position among its dimensions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct MemberAxis {
    pub(super) name: String,
    /// Its index among the variable's dimensions.
    pub(super) position: usize,
    pub(super) count: usize,
    /// The member read.
    pub(super) pick: usize,
}

/// Dimension names that are an ensemble's members (MODEL.md §20).
pub const MEMBER_NAMES: [&str; 4] = ["realization", "ensemble_member", "member", "number"];

/// The index of `dims`' member dimension in `file`, if any.
fn member_position(file: &NcFile, dims: &[String]) -> Option<usize> {
    let realization = |d: &String| {
        file.variable(d)
            .ok()
            .and_then(|c| attr_str(c, "standard_name"))
            .is_some_and(|sn| sn == "realization")
    };
    (dims.iter().position(realization))
        .or_else(|| dims.iter().position(|d| MEMBER_NAMES.contains(&d.as_str())))
}

fn layout(
    file: &NcFile,
    u: &NcVariable,
    v: &NcVariable,
    member: Option<usize>,
) -> Result<Layout, GridError> {
    let dims: Vec<String> = u.dimensions().iter().map(|d| d.name.clone()).collect();
    let vdims: Vec<String> = v.dimensions().iter().map(|d| d.name.clone()).collect();
    if dims != vdims {
        return Err(err(
            "current.grid.v",
            format!(
                "`{}` has dimensions ({}) but `{}` has ({}); they must match",
                u.name(),
                dims.join(", "),
                v.name(),
                vdims.join(", ")
            ),
        ));
    }
    layout_of(file, u, member)
}

/// One velocity variable's layout: which index is time and which depth, and its member
/// dimension with the member `member` picked (the first where `None`).
pub(super) fn layout_of(
    file: &NcFile,
    u: &NcVariable,
    member: Option<usize>,
) -> Result<Layout, GridError> {
    let mut dims: Vec<String> = u.dimensions().iter().map(|d| d.name.clone()).collect();
    let mut shape = u.shape();
    let member = match member_position(file, &dims) {
        Some(position) => {
            let count = shape[position] as usize;
            let pick = member.unwrap_or(0);
            if pick >= count {
                return Err(err(
                    format!("variable `{}`", u.name()),
                    format!(
                        "member {pick} asked for; its `{}` has {count}",
                        dims[position]
                    ),
                ));
            }
            let name = dims.remove(position);
            shape.remove(position);
            Some(MemberAxis {
                name,
                position,
                count,
                pick,
            })
        }
        None if member.is_some_and(|k| k > 0) => {
            return Err(err(
                format!("variable `{}`", u.name()),
                "has no member dimension (MODEL.md §20)",
            ));
        }
        None => None,
    };
    let (time, depth) = match dims.len() {
        2 => (None, None),
        3 => (Some(0), None),
        4 => (Some(0), Some(1)),
        n => {
            return Err(err(
                format!("variable `{}`", u.name()),
                format!(
                    "has {n} dimensions{}; expected (y, x), (time, y, x) or (time, depth, y, x)",
                    if member.is_some() {
                        " besides its members'"
                    } else {
                        ""
                    }
                ),
            ));
        }
    };
    Ok(Layout {
        dims,
        shape,
        time,
        depth,
        member,
    })
}

/// Every frame of `var` (one on a steady grid); [`read_frames`] reads some.
pub(super) fn read_values(
    file: &NcFile,
    var: &NcVariable,
    lay: &Layout,
    depth_index: usize,
    xw: (usize, usize),
    yw: (usize, usize),
    key: &str,
) -> Result<Values, GridError> {
    let all = 0..lay.time.map_or(1, |t| lay.shape[t] as usize);
    read_frames(file, var, lay, depth_index, xw, yw, all, key)
}

/// Frames `range` of `var` (ignored on a steady grid, which has one).
#[allow(clippy::too_many_arguments)]
pub(super) fn read_frames(
    file: &NcFile,
    var: &NcVariable,
    lay: &Layout,
    depth_index: usize,
    xw: (usize, usize),
    yw: (usize, usize),
    range: std::ops::Range<usize>,
    key: &str,
) -> Result<Values, GridError> {
    let units_factor = velocity_units(var, key)?;
    let range = match lay.time {
        Some(_) => range,
        None => 0..1,
    };
    let frames = range.len();
    if frames == 0 {
        return Ok(Values::default());
    }
    let nx = (xw.1 - xw.0 + 1) as u64;
    let ny = (yw.1 - yw.0 + 1) as u64;
    if (frames as u64).saturating_mul(nx).saturating_mul(ny) > MAX_VALUES {
        return Err(err(
            format!("variable `{}`", var.name()),
            format!("the window over the domain holds more than {MAX_VALUES} values"),
        ));
    }
    let slice = |a: usize, b: usize| NcSliceInfoElem::Slice {
        start: a as u64,
        end: b as u64 + 1,
        step: 1,
    };
    let mut sel = Vec::new();
    if lay.time.is_some() {
        sel.push(slice(range.start, range.end - 1));
    }
    if lay.depth.is_some() {
        sel.push(slice(depth_index, depth_index));
    }
    sel.push(slice(yw.0, yw.1));
    sel.push(slice(xw.0, xw.1));
    if let Some(m) = &lay.member {
        sel.insert(m.position, slice(m.pick, m.pick));
    }
    let info = NcSliceInfo { selections: sel };
    let arr = guarded(var.name(), || {
        file.read_variable_slice_as_f64(var.name(), &info)
    })?;
    let mut data: Vec<f64> = arr.iter().copied().collect();
    if data.len() as u64 != frames as u64 * nx * ny {
        return Err(err(
            format!("variable `{}`", var.name()),
            format!(
                "read {} values where the window holds {}",
                data.len(),
                frames as u64 * nx * ny
            ),
        ));
    }
    unpack(var, &mut data, units_factor);
    Ok(Values { data, frames })
}

/// The frame times of the velocity variables' time axis, absolute, and whether the axis is
/// dated (`UNIT since DATE`) rather than plain seconds from an unnamed epoch.
pub(super) fn read_times(
    file: &NcFile,
    lay: &Layout,
) -> Result<Option<(Vec<Epoch>, bool)>, GridError> {
    let Some(t) = lay.time else { return Ok(None) };
    let name = &lay.dims[t];
    let key = format!("variable `{name}`");
    let var = file
        .variable(name)
        .map_err(|_| err(key.clone(), "the time dimension has no coordinate variable"))?;
    let units =
        attr_str(var, "units").ok_or_else(|| err(key.clone(), "the time axis has no `units`"))?;
    let calendar = attr_str(var, "calendar");
    let (scale, epoch) =
        cftime::parse_units(&units, calendar.as_deref()).map_err(|m| err(key.clone(), m))?;
    let raw: Vec<f64> = guarded(name, || file.read_variable_as_f64(name))?
        .iter()
        .copied()
        .collect();
    if raw.iter().any(|x| !x.is_finite()) || raw.windows(2).any(|w| w[1] <= w[0]) {
        return Err(err(key, "the times are not finite and strictly increasing"));
    }
    let base = epoch.unwrap_or(0.0);
    let times = raw.iter().map(|&x| base + x * scale).collect();
    Ok(Some((times, epoch.is_some())))
}

/// Appends a later file's frame times to the series so far (MODEL.md §17: in time order,
/// without overlap, all dated or none); returns how many it holds. `key` names the file.
pub(super) fn append_times(
    key: &str,
    series: &mut Option<(Vec<Epoch>, bool)>,
    more: Option<(Vec<Epoch>, bool)>,
) -> Result<usize, GridError> {
    let (Some((t, dated)), Some((before, first_dated))) = (more, series.as_mut()) else {
        return Err(err(
            key,
            "a forecast in several files needs a time axis in every file",
        ));
    };
    if dated != *first_dated {
        return Err(err(
            key,
            "its time axis is dated and the first file's is not, or the reverse",
        ));
    }
    let last = before[before.len() - 1];
    if t[0] <= last {
        return Err(err(
            key,
            format!(
                "its first frame ({}) is not after the previous files' last ({}): the files \
                 must be listed in time order, without overlap",
                cftime::format(t[0]),
                cftime::format(last)
            ),
        ));
    }
    let count = t.len();
    before.extend(t);
    Ok(count)
}

/// The velocity variables of a file, their layout and spatial axes, checked (MODEL.md §15):
/// where [`read`] and [`inspect`] both start. `depth_key` names the setting a bad depth
/// index came from.
struct Velocities<'a> {
    un: String,
    vn: String,
    uvar: &'a NcVariable,
    vvar: &'a NcVariable,
    lay: Layout,
    xa: Axis,
    ya: Axis,
}

fn velocities<'a>(
    file: &'a NcFile,
    u: Option<&str>,
    v: Option<&str>,
    depth_index: usize,
    depth_key: &str,
    member: Option<usize>,
) -> Result<Velocities<'a>, GridError> {
    let (un, vn) = velocity_names(file, u, v)?;
    let uvar = file
        .variable(&un)
        .map_err(|e| err("current.grid.u", e.to_string()))?;
    let vvar = file
        .variable(&vn)
        .map_err(|e| err("current.grid.v", e.to_string()))?;
    let lay = layout(file, uvar, vvar, member)?;
    if let Some(d) = lay.depth
        && depth_index as u64 >= lay.shape[d]
    {
        return Err(err(
            depth_key,
            format!(
                "{depth_index} is out of range: `{}` has {} depth level{} (0..{})",
                lay.dims[d],
                lay.shape[d],
                if lay.shape[d] == 1 { "" } else { "s" },
                lay.shape[d].saturating_sub(1)
            ),
        ));
    }
    let n = lay.dims.len();
    let xa = read_axis(file, &lay.dims[n - 1], true)?;
    let ya = read_axis(file, &lay.dims[n - 2], false)?;
    if xa.metres.is_some() != ya.metres.is_some() {
        return Err(err(
            format!("variable `{}`", xa.name),
            format!("one axis is geographic and `{}` is not", ya.name),
        ));
    }
    Ok(Velocities {
        un,
        vn,
        uvar,
        vvar,
        lay,
        xa,
        ya,
    })
}

/// Reads the grid a scenario asks for, checked against MODEL.md §15, and the mission's
/// start instant (`start_time`, or the first frame's time).
/// What a 3-D grid's depth dimension holds.
#[derive(Debug, Clone, PartialEq)]
pub enum Vertical {
    /// z-levels: one depth per level, metres, positive down, strictly increasing.
    Z(Vec<f64>),
    /// ROMS/CROCO s-coordinates or sigma levels: each level's depth at each node.
    S(super::sigma::SCoordinate),
}

/// The depth levels of a 3-D grid (MODEL.md §19): the 1-D coordinate variable of the
/// velocities' depth dimension, metres, positive down (a `positive = "up"` axis is turned
/// over), strictly increasing; or a CF parametric s-coordinate or sigma axis with its
/// stretching and bathymetry ([`super::sigma`]). A grid with no depth dimension cannot feed
/// a 3-D scenario.
pub fn depth_levels(req: &GridRequest) -> Result<Vertical, GridError> {
    let Some(first_path) = req.files.first() else {
        return Err(err(
            "current.grid.file",
            "a file, or a list of at least one",
        ));
    };
    let file = open(first_path, None)?;
    let (un, vn) = velocity_names(&file, req.u.as_deref(), req.v.as_deref())?;
    let var = |n: &str, key: &'static str| file.variable(n).map_err(|e| err(key, e.to_string()));
    // u's own layout: on a C-grid u and v sit on different horizontal dimensions, the same
    // depth dimension.
    var(&vn, "current.grid.v")?;
    let lay = layout_of(&file, var(&un, "current.grid.u")?, None)?;
    let Some(d) = lay.depth else {
        return Err(err(
            "current.grid",
            format!(
                "a depth dimension for a 3-D scenario (velocities (time, depth, y, x)): `{un}` \
                 has ({})",
                lay.dims.join(", ")
            ),
        ));
    };
    let name = &lay.dims[d];
    let key = format!("variable `{name}`");
    let axis = file.variable(name).map_err(|_| {
        err(
            key.clone(),
            "the depth dimension has no coordinate variable of the same name (z-levels in \
             metres)",
        )
    })?;
    let scale = match attr_str(axis, "units").unwrap_or_default().as_str() {
        "m" | "metre" | "meter" | "metres" | "meters" | "" => 1.0,
        "km" => 1000.0,
        other => {
            return Err(err(
                key,
                format!(
                    "units `{other}`: expected depths in m (z-levels; sigma levels are not read in 3-D)"
                ),
            ));
        }
    };
    // ROMS/CROCO's s-coordinates (and sigma levels) are fractions of the local depth, not
    // metres.
    let standard = attr_str(axis, "standard_name").unwrap_or_default();
    if standard.starts_with("ocean_s_coordinate") || standard.starts_with("ocean_sigma") {
        return s_coordinate(&file, name, &standard).map(Vertical::S);
    }
    let up = attr_str(axis, "positive").is_some_and(|p| p.eq_ignore_ascii_case("up"));
    let depths: Vec<f64> = guarded(name, || file.read_variable_as_f64(name))?
        .iter()
        .map(|&z| if up { -z * scale } else { z * scale })
        .collect();
    let bad = |z: &f64| !z.is_finite() || *z < 0.0;
    if depths.iter().any(bad) || depths.windows(2).any(|w| w[1] <= w[0]) {
        return Err(err(
            key,
            format!(
                "depths {depths:?}: expected finite levels >= 0 m, strictly increasing \
                 downwards (z-levels; a sigma axis needs its standard_name)"
            ),
        ));
    }
    Ok(Vertical::Z(depths))
}

/// A CF parametric vertical axis (Appendix D) named `axis` with standard name `standard`:
/// its terms from `formula_terms` (`s: .. C: .. depth: .. depth_c: ..`, or `sigma: ..
/// depth: ..`), else ROMS's names (`Cs_r`, `h`, `hc`); the free surface at its mean.
fn s_coordinate(
    file: &NcFile,
    axis: &str,
    standard: &str,
) -> Result<super::sigma::SCoordinate, GridError> {
    use super::sigma::{SCoordinate, Transform};
    let key = format!("variable `{axis}`");
    let terms = file
        .variable(axis)
        .ok()
        .and_then(|v| attr_str(v, "formula_terms"))
        .unwrap_or_default();
    let words: Vec<&str> = terms.split_whitespace().collect();
    let term = |name: &str, fallback: &str| -> String {
        words
            .windows(2)
            .find(|w| w[0].trim_end_matches(':') == name && w[0].ends_with(':'))
            .map_or(fallback.to_owned(), |w| w[1].to_owned())
    };
    let read = |name: &str| -> Result<Vec<f64>, GridError> {
        file.variable(name).map_err(|_| {
            err(
                key.clone(),
                format!(
                    "standard_name `{standard}` needs the variable `{name}` (formula_terms                      `{terms}`)"
                ),
            )
        })?;
        Ok(guarded(name, || file.read_variable_as_f64(name))?
            .iter()
            .copied()
            .collect())
    };
    let (t, s, c) = match standard {
        "ocean_sigma_coordinate" => {
            let s = read(&term("sigma", axis))?;
            (Transform::Sigma, s.clone(), s)
        }
        "ocean_s_coordinate_g1" | "ocean_s_coordinate_g2" => {
            let dc = read(&term("depth_c", "hc"))?;
            let Some(&depth_c) = dc.first().filter(|d| d.is_finite() && **d >= 0.0) else {
                return Err(err(
                    key,
                    format!("depth_c {dc:?}: expected one number >= 0 m"),
                ));
            };
            let t = if standard.ends_with("g1") {
                Transform::G1 { depth_c }
            } else {
                Transform::G2 { depth_c }
            };
            (t, read(&term("s", axis))?, read(&term("C", "Cs_r"))?)
        }
        other => {
            return Err(err(
                key,
                format!(
                    "standard_name `{other}`: expected ocean_s_coordinate_g1,                      ocean_s_coordinate_g2 or ocean_sigma_coordinate"
                ),
            ));
        }
    };
    let depth = term("depth", "h");
    let h = read(&depth)?;
    let dims = file
        .variable(&depth)
        .map(|v| v.shape().iter().map(|&d| d as usize).collect::<Vec<_>>())
        .unwrap_or_default();
    let [ny, nx] = dims[..] else {
        return Err(err(
            format!("variable `{depth}`"),
            format!(
                "the bathymetry must be 2-D (eta_rho, xi_rho), it has {} dimensions",
                dims.len()
            ),
        ));
    };
    if s.len() != c.len() || s.is_empty() {
        return Err(err(
            key,
            format!(
                "{} levels of s and {} of C: expected the same, at least one",
                s.len(),
                c.len()
            ),
        ));
    }
    if h.iter().any(|d| !d.is_finite() || *d <= 0.0) {
        return Err(err(format!("variable `{depth}`"), "expected depths > 0 m"));
    }
    Ok(SCoordinate::new(t, &s, &c, &h, nx, ny))
}

/// One file of a forecast: its velocities, the layout read by, and its frames.
type Series<'a> = (
    &'a NcFile,
    &'a NcVariable,
    &'a NcVariable,
    &'a Layout,
    usize,
);

/// A window's indices `w` of an axis of `len` nodes in the file's order (`rev`: the file's
/// axis runs the other way).
fn file_window(w: (usize, usize), len: usize, rev: bool) -> (usize, usize) {
    if rev {
        (len - 1 - w.1, len - 1 - w.0)
    } else {
        w
    }
}

/// The files of a forecast after the first (MODEL.md §17): each on the first's grid (the
/// same axes and dimensions), its frames later, appended to `times`.
fn more_series<'a>(
    req: &GridRequest,
    more_files: &'a [NcFile],
    lay: &'a Layout,
    [xa, ya]: [&Axis; 2],
    times: &mut Option<(Vec<f64>, bool)>,
) -> Result<Vec<Series<'a>>, GridError> {
    let mut series = Vec::new();
    for (k, more) in more_files.iter().enumerate() {
        let key = format!("current.grid.file[{}]", k + 1);
        let path = &req.files[k + 1];
        let m = velocities(
            more,
            req.u.as_deref(),
            req.v.as_deref(),
            req.depth_index,
            "current.grid.depth_index",
            req.member,
        )?;
        let same_axis = |a: &Axis, b: &Axis| a.values == b.values && a.metres == b.metres;
        if !same_axis(&m.xa, xa) || !same_axis(&m.ya, ya) || m.lay.dims != lay.dims {
            return Err(err(
                key,
                format!(
                    "`{}` is not on the grid of `{}` (the same axes and dimensions)",
                    path.display(),
                    req.files[0].display()
                ),
            ));
        }
        let count = append_times(&key, times, read_times(more, &m.lay)?)?;
        // The layout is the first file's (the same dimensions), with this file's frames.
        series.push((more, m.uvar, m.vvar, lay, count));
    }
    Ok(series)
}

/// Frame `k` of the forecast, counted across its files, in the window `(fxw, fyw)` (the
/// file's order).
fn read_frame(
    series: &[Series],
    k: usize,
    depth_index: usize,
    fxw: (usize, usize),
    fyw: (usize, usize),
) -> Result<(Values, Values), GridError> {
    let (mut f, mut local) = (0, k);
    while local >= series[f].4 {
        local -= series[f].4;
        f += 1;
    }
    let (file, uvar, vvar, lay, _) = series[f];
    let one = local..local + 1;
    let d = depth_index;
    let u = read_frames(file, uvar, lay, d, fxw, fyw, one.clone(), "current.grid.u")?;
    let v = read_frames(file, vvar, lay, d, fxw, fyw, one, "current.grid.v")?;
    Ok((u, v))
}

/// A projected grid's map projection (MODEL.md §17), and where cell (0, 0) lies on the
/// grid's axes (metres): `origin_xy`, or `origin_lonlat` through the projection.
fn placement(
    req: &GridRequest,
    file: &NcFile,
    uvar: &NcVariable,
    geographic: bool,
) -> Result<(Option<Mapping>, [f64; 2]), GridError> {
    let mapping = match geographic {
        true => None,
        false => match grid_mapping(file, uvar)? {
            Some(Defined::Projected(m)) => Some(m),
            Some(Defined::Geographic) | None => None,
        },
    };
    let origin_xy = match (&mapping, req.origin_lonlat, req.origin_xy) {
        (Some(_), Some(_), Some(_)) => {
            return Err(err(
                "domain.origin_xy",
                "only one of domain.origin_xy and domain.origin_lonlat: on a grid with a \
                 grid_mapping, origin_lonlat places cell (0, 0) at its projection",
            ));
        }
        (Some(m), Some(ll), None) => m.forward(ll).map_err(|e| err("domain.origin_lonlat", e))?,
        (_, _, xy) => xy.unwrap_or([0.0, 0.0]),
    };
    Ok((mapping, origin_xy))
}

/// The axes in the domain's cells, each increasing, and whether the file's runs the other
/// way: lon/lat through §15's frame (longitudes shifted into the origin's convention),
/// metres from `origin_xy`.
fn axes_in_cells(
    req: &GridRequest,
    xa: &Axis,
    ya: &Axis,
    origin_xy: [f64; 2],
) -> Result<(Vec<f64>, bool, Vec<f64>, bool), GridError> {
    if xa.metres.is_none() {
        let proj = local_frame(req)?;
        let [lon0, lat0] = [proj.lon0, proj.lat0];
        let (kx, ky) = proj.cells_per_degree();
        // Shift the grid's longitudes into the origin's convention (0..360 or -180..180).
        let grid_360 = xa.values.iter().all(|&x| x >= 0.0) && xa.values.iter().any(|&x| x > 180.0);
        let grid_180 = xa.values.iter().any(|&x| x < 0.0);
        let shift = if grid_360 && lon0 < 0.0 {
            -360.0
        } else if grid_180 && lon0 > 180.0 {
            360.0
        } else {
            0.0
        };
        let (xs, xr) = to_cells(&xa.values, |lon| (lon + shift - lon0) * kx);
        let (ys, yr) = to_cells(&ya.values, |lat| (lat - lat0) * ky);
        Ok((xs, xr, ys, yr))
    } else {
        let cell = req.cell_size_m;
        let (mx, my) = (xa.metres.unwrap_or(1.0), ya.metres.unwrap_or(1.0));
        let [x0, y0] = origin_xy;
        let (xs, xr) = to_cells(&xa.values, |x| (x * mx - x0) / cell);
        let (ys, yr) = to_cells(&ya.values, |y| (y * my - y0) / cell);
        Ok((xs, xr, ys, yr))
    }
}

/// The window of `axis` (cells) that covers the domain's `0..extent`, or an error naming
/// the axis variable `a`.
fn covered(
    axis: &[f64],
    extent: f64,
    a: &Axis,
    geographic: bool,
) -> Result<(usize, usize), GridError> {
    window(axis, extent).ok_or_else(|| {
        err(
            format!("variable `{}`", a.name),
            format!(
                "the grid spans {:.3}..{:.3} cells along this axis, which does not cover \
                 the domain's 0..{extent}{}",
                axis[0],
                axis[axis.len() - 1],
                if geographic {
                    ""
                } else {
                    " (domain.origin_xy places cell (0, 0) on the grid's axes, metres)"
                }
            ),
        )
    })
}

/// The window's values re-ordered into increasing x and y (`rev` where the file runs the
/// other way), and its land: a node missing u or v at some frame.
fn in_axis_order(
    ud: &[f64],
    vd: &[f64],
    frames: usize,
    [nx, ny]: [usize; 2],
    [xrev, yrev]: [bool; 2],
) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut u = vec![0.0; frames * nx * ny];
    let mut v = vec![0.0; frames * nx * ny];
    let mut land_nodes = vec![false; nx * ny];
    for k in 0..frames {
        for j in 0..ny {
            let fj = if yrev { ny - 1 - j } else { j };
            for i in 0..nx {
                let fi = if xrev { nx - 1 - i } else { i };
                let src = (k * ny + fj) * nx + fi;
                let dst = (k * ny + j) * nx + i;
                let (a, b) = (ud[src], vd[src]);
                if a.is_nan() || b.is_nan() {
                    land_nodes[j * nx + i] = true;
                } else {
                    u[dst] = a;
                    v[dst] = b;
                }
            }
        }
    }
    (u, v, land_nodes)
}

/// Eastward/northward components turned onto a projected grid's X/Y by the local angle from
/// +Y to true north (MODEL.md §17), at node `at(x, y)` (metres on the grid) of the axes
/// `(xs, ys)` (cells); an error names the velocity variable `un`.
fn turn_onto_grid(
    m: &Mapping,
    at: impl Fn(f64, f64) -> [f64; 2],
    (xs, ys): (&[f64], &[f64]),
    (u, v): (&mut [f64], &mut [f64]),
    un: &str,
) -> Result<(), GridError> {
    let (nx, ny) = (xs.len(), ys.len());
    let frames = u.len() / (nx * ny).max(1);
    for (j, y) in ys.iter().enumerate() {
        for (i, x) in xs.iter().enumerate() {
            let a = m.north_angle(at(*x, *y)).map_err(|e| {
                err(
                    format!("variable `{un}`"),
                    format!("eastward components cannot be turned onto the grid: {e}"),
                )
            })?;
            let (sa, ca) = a.sin_cos();
            for k in 0..frames {
                let n = (k * ny + j) * nx + i;
                let (e, north) = (u[n], v[n]);
                u[n] = e * ca + north * sa;
                v[n] = -e * sa + north * ca;
            }
        }
    }
    Ok(())
}

/// A rectilinear file's grid (`reader::read` decided it is one), from its first file
/// `file`, opened into `hash`, and the rest of the request's files.
pub(super) fn read_rectilinear(
    req: &GridRequest,
    file: &NcFile,
    mut hash: sha2::Sha256,
) -> Result<Grid, GridError> {
    use sha2::Digest;
    let Velocities {
        un,
        vn,
        uvar,
        vvar,
        lay,
        xa,
        ya,
    } = velocities(
        file,
        req.u.as_deref(),
        req.v.as_deref(),
        req.depth_index,
        "current.grid.depth_index",
        req.member,
    )?;
    let geographic = xa.metres.is_none();
    let cell = req.cell_size_m;
    if geographic && req.origin_xy.is_some() {
        return Err(err(
            "domain.origin_xy",
            "a projected grid (axes in metres or km); this grid is lon/lat, placed by \
             domain.origin_lonlat",
        ));
    }
    let (mapping, origin_xy) = placement(req, file, uvar, geographic)?;
    let (xs, xrev, ys, yrev) = axes_in_cells(req, &xa, &ya, origin_xy)?;
    let xw = covered(&xs, req.extent[0], &xa, geographic)?;
    let yw = covered(&ys, req.extent[1], &ya, geographic)?;
    // Window indices in the file's order.
    let fxw = file_window(xw, xs.len(), xrev);
    let fyw = file_window(yw, ys.len(), yrev);
    // Units first: a file in the wrong units is named before its times are looked at.
    velocity_units(uvar, "current.grid.u")?;
    velocity_units(vvar, "current.grid.v")?;
    let mut times = read_times(file, &lay)?;
    // A forecast in several files (MODEL.md §17): the same grid, frames later file by file.
    let mut more_files = Vec::new();
    for path in req.files.iter().skip(1) {
        let more = open(path, Some(&mut hash))?;
        more_files.push(more);
    }
    // Each file's velocities and how many frames it holds.
    let mut series = vec![(
        file,
        uvar,
        vvar,
        &lay,
        times.as_ref().map_or(1, |t| t.0.len()),
    )];
    series.extend(more_series(req, &more_files, &lay, [&xa, &ya], &mut times)?);

    let (start, dated, times_s) = mission_start(req, times)?;
    // The frames the mission needs, one read at a time (MODEL.md §17).
    let (mut uv, mut vv) = (Values::default(), Values::default());
    let span = frame_span(&times_s, req.arrival_bound, |k| {
        let (u, v) = read_frame(&series, k, req.depth_index, fxw, fyw)?;
        let peak = peak_speed(&u.data, &v.data);
        uv.data.extend(u.data);
        uv.frames += 1;
        vv.data.extend(v.data);
        vv.frames += 1;
        Ok(peak)
    })?;
    let times_s = times_s[span.clone()].to_vec();
    let frames_in_files = series.iter().map(|s| s.4).sum::<usize>();

    // Re-order the window into increasing x and y, and find land.
    let (nx, ny) = (xw.1 - xw.0 + 1, yw.1 - yw.0 + 1);
    let frames = uv.frames;
    let (mut u, mut v, land_nodes) =
        in_axis_order(&uv.data, &vv.data, frames, [nx, ny], [xrev, yrev]);
    super::grid::zero_at_land(&mut u, &mut v, &land_nodes);
    let (xs, ys) = (xs[xw.0..=xw.1].to_vec(), ys[yw.0..=yw.1].to_vec());
    // Eastward/northward components on a projected grid turn onto its X/Y by the local
    // angle from +Y to true north (MODEL.md §17).
    let rotated = mapping.is_some() && is_geographic_component(uvar);
    if let (Some(m), true) = (&mapping, rotated) {
        let at = |x: f64, y: f64| [origin_xy[0] + x * cell, origin_xy[1] + y * cell];
        turn_onto_grid(m, at, (&xs, &ys), (&mut u, &mut v), &un)?;
    }
    let land = super::grid::land_cells(&land_nodes, nx, ny);
    let sha256 = hex(&hash.finalize());
    Ok(Grid {
        origin: GridOrigin {
            files: req.files.clone(),
            sha256,
            u_variable: un,
            v_variable: vn,
            geographic,
            start_epoch: start,
            dated,
            mapping,
            origin_xy,
            rotated,
        },
        xs,
        ys,
        times_s,
        u,
        v,
        land,
        land_nodes,
        clamp_to: req.extent,
        curvilinear: None,
        frames_read: FramesRead::new(span.start, frames, frames_in_files),
    })
}

/// §15's frame about `domain.origin_lonlat`, which a geographic grid needs.
pub(super) fn local_frame(req: &GridRequest) -> Result<Projection, GridError> {
    let Some([lon0, lat0]) = req.origin_lonlat else {
        return Err(err(
            "domain.origin_lonlat",
            "a geographic grid needs the domain's origin as [lon, lat] degrees",
        ));
    };
    Ok(Projection {
        lon0,
        lat0,
        cell_size_m: req.cell_size_m,
    })
}

/// The mission's start on the grid's time axis (`start_time`, else the first frame), whether
/// the axis is dated, and the frame times relative to that start (MODEL.md §15, §17).
pub(super) fn mission_start(
    req: &GridRequest,
    times: Option<(Vec<Epoch>, bool)>,
) -> Result<(f64, bool, Vec<f64>), GridError> {
    let first = times.as_ref().map(|t| t.0[0]);
    // A grid without a time axis takes a date, as a dated axis does.
    let dated = times.as_ref().is_none_or(|t| t.1);
    let show = |t: f64| {
        if dated {
            cftime::format(t)
        } else {
            format!("{t} s on the grid's time axis")
        }
    };
    // The mission starts at `start_time`, else at the first frame (a steady grid without
    // either has no absolute time; 0 stands for it).
    let start = match (req.start_time, dated) {
        (Some(StartTime::Date(e)), true) => e,
        (Some(StartTime::Seconds(x)), false) => x,
        (Some(StartTime::Date(_)), false) => {
            return Err(err(
                "mission.start_time",
                "a number, seconds on the grid's time axis: its units are plain seconds with \
                 no date (MODEL.md §17)",
            ));
        }
        (Some(StartTime::Seconds(_)), true) => {
            return Err(err(
                "mission.start_time",
                "a UTC date and time: the grid's time axis is dated (a number is for an axis \
                 in plain seconds)",
            ));
        }
        (None, _) => first.unwrap_or(0.0),
    };
    if let (Some(_), Some((t, _))) = (req.start_time, &times) {
        let last = t[t.len() - 1];
        if start > last {
            return Err(err(
                "mission.start_time",
                format!(
                    "{} is after the grid's last frame ({})",
                    show(start),
                    show(last)
                ),
            ));
        }
    }
    let times_s: Vec<f64> = match &times {
        Some((t, _)) => t.iter().map(|&x| x - start).collect(),
        None => vec![0.0],
    };

    Ok((start, dated, times_s))
}

/// The first and last frame, as `grid-info` shows them.
pub(super) fn time_range(times: Option<(Vec<Epoch>, bool)>) -> Option<[String; 2]> {
    times.map(|(t, dated)| {
        let show = |x: f64| {
            if dated {
                cftime::format(x)
            } else {
                format!("{x} s (plain seconds, no date)")
            }
        };
        [show(t[0]), show(t[t.len() - 1])]
    })
}

/// A variable as `grid-info` lists it: `name(dims) [units]`.
fn variable_line(v: &NcVariable) -> String {
    let dims: Vec<&str> = v.dimensions().iter().map(|d| d.name.as_str()).collect();
    let units = attr_str(v, "units")
        .map(|u| format!(" [{u}]"))
        .unwrap_or_default();
    format!("{}({}){units}", v.name(), dims.join(", "))
}

/// Which nodes are land (u or v missing at some frame; `nodes` a frame's count) and the
/// fastest current anywhere else, m/s.
fn land_and_peak(u: &[f64], v: &[f64], nodes: usize) -> (Vec<bool>, f64) {
    let mut land = vec![false; nodes];
    let mut peak: f64 = 0.0;
    for (idx, (a, b)) in u.iter().zip(v).enumerate() {
        if a.is_nan() || b.is_nan() {
            land[idx % nodes] = true;
        } else {
            peak = peak.max(a.hypot(*b));
        }
    }
    (land, peak)
}

/// `grid-info`'s layout line: what a scenario for the file needs to place it.
fn layout_line(geographic: bool, mapped: bool) -> &'static str {
    match (geographic, mapped) {
        (true, _) => "rectilinear geographic (lon/lat): a scenario needs domain.origin_lonlat",
        (false, true) => {
            "projected with a CF grid mapping: lon/lat go through it; domain.origin_lonlat \
             or domain.origin_xy places cell (0, 0)"
        }
        (false, false) => {
            "projected (metres), no grid mapping: domain.origin_xy places cell (0, 0); lon/lat \
             use MODEL.md §15's frame about domain.origin_lonlat"
        }
    }
}

/// `grid-info`'s components line: how the velocities are turned onto the grid's axes.
fn components_line(eastward: bool, geographic: bool, mapped: bool) -> &'static str {
    match (eastward, mapped) {
        (true, true) => "eastward/northward: turned onto the grid's X/Y by its angle to north",
        (true, false) if !geographic => {
            "eastward/northward on a grid without a mapping: taken as along its X/Y"
        }
        (true, false) => "eastward/northward",
        (false, _) => "along the grid's axes (no eastward/northward standard_name)",
    }
}

/// A file's variables, one line each, as `grid-info` lists them.
pub(super) fn variable_lines(file: &NcFile) -> Result<Vec<String>, GridError> {
    let vars = file
        .variables()
        .map_err(|e| err("current.grid.file", e.to_string()))?;
    Ok(vars.iter().map(variable_line).collect())
}

/// `grid-info` of a rectilinear file (`reader::inspect` decided it is one).
pub(super) fn inspect_rectilinear(
    file: &NcFile,
    path: &Path,
    depth_index: usize,
    variables: Vec<String>,
) -> Result<GridInfo, GridError> {
    let Velocities {
        un,
        vn,
        uvar,
        vvar,
        lay,
        xa,
        ya,
    } = velocities(file, None, None, depth_index, "--depth-index", None)?;
    let range = |a: &Axis| {
        let lo = a.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        [lo, hi]
    };
    let (nx, ny) = (xa.values.len(), ya.values.len());
    let uv = read_values(file, uvar, &lay, depth_index, (0, nx - 1), (0, ny - 1), "u")?;
    let vv = read_values(file, vvar, &lay, depth_index, (0, nx - 1), (0, ny - 1), "v")?;
    let (land, peak) = land_and_peak(&uv.data, &vv.data, nx * ny);
    let times = read_times(file, &lay)?;
    let geographic = xa.metres.is_none();
    let mapping = match geographic {
        true => None,
        false => match grid_mapping(file, uvar)? {
            Some(Defined::Projected(m)) => Some(m),
            _ => None,
        },
    };
    let layout = layout_line(geographic, mapping.is_some());
    let components = components_line(is_geographic_component(uvar), geographic, mapping.is_some());
    // Where the nodes are on the globe: directly on a lon/lat grid, through the mapping on
    // a mapped one (its boundary sampled), not at all on an unmapped projected one.
    let (mx, my) = (xa.metres.unwrap_or(1.0), ya.metres.unwrap_or(1.0));
    let to_lonlat = |x: f64, y: f64| -> Option<[f64; 2]> {
        match (&mapping, geographic) {
            (_, true) => Some([x, y]),
            (Some(m), false) => m.inverse([x * mx, y * my]).ok(),
            (None, false) => None,
        }
    };
    let [x0, x1] = range(&xa);
    let [y0, y1] = range(&ya);
    let boundary: Vec<[f64; 2]> = (0..=16)
        .flat_map(|k| {
            let f = k as f64 / 16.0;
            let (x, y) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
            [(x, y0), (x, y1), (x0, y), (x1, y)]
        })
        .filter_map(|(x, y)| to_lonlat(x, y))
        .collect();
    let sea_lonlat = sea_nodes(&land, nx, ny)
        .into_iter()
        .filter_map(|(i, j)| to_lonlat(xa.values[i], ya.values[j]))
        .collect();
    Ok(GridInfo {
        lonlat_extent: crate::model::geo::lonlat_range(&boundary),
        sea_lonlat,
        file: path.display().to_string(),
        format: format!("{:?}", file.format()),
        variables,
        u: un,
        v: vn,
        dimensions: lay
            .dims
            .iter()
            .zip(&lay.shape)
            .map(|(d, s)| format!("{d} = {s}"))
            .collect(),
        geographic,
        layout: layout.to_owned(),
        curvilinear: false,
        mapping: mapping.map(|m| [m.source().to_owned(), m.definition().to_owned()]),
        components: components.to_owned(),
        axis_units: [xa.units.clone(), ya.units.clone()],
        x_range: range(&xa),
        y_range: range(&ya),
        x_axis: xa.name,
        y_axis: ya.name,
        nodes: [nx, ny],
        depth_levels: lay.depth.map(|d| lay.shape[d] as usize),
        members: lay.member.as_ref().map(|m| (m.name.clone(), m.count)),
        frames: uv.frames,
        time_range: time_range(times),
        land_fraction: land.iter().filter(|&&l| l).count() as f64 / land.len() as f64,
        peak_speed_mps: peak,
    })
}
