//! Reading curvilinear grids and ROMS/CROCO C-grids (MODEL.md §17): velocities on 2-D
//! lon/lat (or x/y metres) nodes with no 1-D axes, and the staggered u/v of an Arakawa C-grid
//! averaged to its rho points, masked and turned to east/north by `angle`.
//!
//! What both become is a [`Grid`] whose cell is found by [`Curvilinear::locate`]; values,
//! land, time and the mission's start follow §15 as on a rectilinear grid (`field::netcdf`).

use netcdf_reader::{NcFile, NcVariable};

use super::curvilinear::Curvilinear;
use super::grid::{FramesRead, Grid, GridOrigin};
use super::netcdf::{
    GridError, GridInfo, GridRequest, Layout, append_times, attr_str, err, frame_span, guarded,
    is_geographic_component, layout_of, local_frame, mission_start, open, peak_speed, read_times,
    read_values, sea_nodes, time_range, velocity_names,
};

/// How a file places its velocities (MODEL.md §15, §17), decided from the velocities'
/// dimensions and the coordinates on them, never from which 1-D variables merely exist:
///
/// | u and v on                       | their horizontal dimensions have        | layout      |
/// |----------------------------------|-----------------------------------------|-------------|
/// | different horizontal dimensions  | anything                                | C-grid      |
/// | the same dimensions              | 1-D coordinates (degrees or a length)   | rectilinear |
/// | the same dimensions              | none, or 1-D grid indices               | curvilinear |
///
/// CROCO writes 1-D `xi_rho`, `eta_rho`, `xi_u`, `eta_v` (grid indices, `axis = "X"`, no
/// units) beside its 2-D `lon_rho`/`lat_rho`: those place nothing, so they decide nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Placement {
    Rectilinear,
    Curvilinear,
    CGrid,
}

pub(super) fn placement(file: &NcFile, u: &NcVariable, v: &NcVariable) -> Placement {
    let horizontal = |var: &NcVariable| -> Vec<String> {
        let dims = var.dimensions();
        dims.iter()
            .skip(dims.len().saturating_sub(2))
            .map(|d| d.name.clone())
            .collect()
    };
    let (uh, vh) = (horizontal(u), horizontal(v));
    if uh.len() < 2 {
        return Placement::Rectilinear;
    }
    if uh != vh && vh.len() == 2 {
        return Placement::CGrid;
    }
    if uh.iter().all(|d| is_coordinate_axis(file, d)) {
        Placement::Rectilinear
    } else {
        Placement::Curvilinear
    }
}

/// Whether dimension `dim` has a 1-D coordinate variable that places nodes: one of that
/// name that is not a grid index (CF's `*_grid_index` standard names, or no `units` on a
/// variable not named as a longitude or latitude; a unitless `lon` still places).
fn is_coordinate_axis(file: &NcFile, dim: &str) -> bool {
    let Ok(var) = file.variable(dim) else {
        return false;
    };
    if var.dimensions().len() != 1 {
        return false;
    }
    if attr_str(var, "standard_name").is_some_and(|s| s.contains("grid_index")) {
        return false;
    }
    let named =
        ["lon", "longitude", "lat", "latitude"].contains(&dim.to_ascii_lowercase().as_str());
    attr_str(var, "units").is_some_and(|u| !u.trim().is_empty()) || named
}

/// The 2-D coordinates named by `coordinates`, or found by standard name, of the nodes'
/// `shape` (`dims` name them in messages): `(x, y, geographic)` variable names.
fn coordinates(
    file: &NcFile,
    u: &NcVariable,
    dims: [&str; 2],
    shape: [usize; 2],
) -> Result<(String, String, bool), GridError> {
    let vars = file
        .variables()
        .map_err(|e| err("current.grid.file", e.to_string()))?;
    // On the rho points' shape: a C-grid's u and v are each on other dimensions.
    let on_dims = |v: &NcVariable| v.shape() == [shape[0] as u64, shape[1] as u64];
    let listed: Vec<String> = attr_str(u, "coordinates")
        .map(|c| c.split_whitespace().map(str::to_owned).collect())
        .unwrap_or_default();
    let find = |standard: &str, names: &[&str]| {
        let candidates = vars.iter().filter(|v| on_dims(v));
        let mut by_listed = candidates
            .clone()
            .filter(|v| listed.iter().any(|l| l == v.name()));
        let matches = |v: &&NcVariable| {
            attr_str(v, "standard_name").as_deref() == Some(standard)
                || names.contains(&v.name().to_ascii_lowercase().as_str())
        };
        by_listed
            .find(matches)
            .or_else(|| candidates.clone().find(matches))
            .map(|v| v.name().to_owned())
    };
    // ROMS says which with `spherical`; a file without it is geographic where it has lon/lat.
    let lon = find(
        "longitude",
        &["lon", "longitude", "lon_rho", "nav_lon", "glamt"],
    );
    let lat = find(
        "latitude",
        &["lat", "latitude", "lat_rho", "nav_lat", "gphit"],
    );
    // ROMS writes 1/0 (or the character 'T'/'F', which does not read as a number: then the
    // coordinates decide); only a 0 says Cartesian.
    let spherical = guarded("spherical", || file.read_variable_as_f64("spherical"))
        .ok()
        .and_then(|a| a.iter().next().copied())
        .is_none_or(|x| x != 0.0);
    if let (true, Some(x), Some(y)) = (spherical, lon, lat) {
        return Ok((x, y, true));
    }
    let px = find("projection_x_coordinate", &["x_rho", "x"]);
    let py = find("projection_y_coordinate", &["y_rho", "y"]);
    match (px, py) {
        (Some(x), Some(y)) => Ok((x, y, false)),
        _ => Err(err(
            format!("variable `{}`", u.name()),
            format!(
                "its dimensions ({}) have no 1-D coordinate variables, and no 2-D longitude and \
                 latitude (or x/y in metres) on them were found: name them in its \
                 `coordinates` attribute",
                dims.join(", ")
            ),
        )),
    }
}

/// A 2-D variable on `(ny, nx)`, read whole.
fn read_2d(file: &NcFile, name: &str, ny: usize, nx: usize) -> Result<Vec<f64>, GridError> {
    let values: Vec<f64> = guarded(name, || file.read_variable_as_f64(name))?
        .iter()
        .copied()
        .collect();
    if values.len() != nx * ny {
        return Err(err(
            format!("variable `{name}`"),
            format!(
                "holds {} values where ({ny}, {nx}) needs {}",
                values.len(),
                nx * ny
            ),
        ));
    }
    Ok(values)
}

/// The index window `cols x rows` (inclusive) of a lattice `nx` nodes wide, `nodes` in all.
struct Window {
    nx: usize,
    nodes: usize,
    cols: (usize, usize),
    rows: (usize, usize),
}

impl Window {
    /// The window of each of `layers` consecutive `[node]` layers of `a`.
    fn crop<T: Copy>(&self, a: &[T], layers: usize) -> Vec<T> {
        let (i0, i1) = self.cols;
        let mut out = Vec::new();
        for k in 0..layers {
            for j in self.rows.0..=self.rows.1 {
                let row = k * self.nodes + j * self.nx;
                out.extend_from_slice(&a[row + i0..=row + i1]);
            }
        }
        out
    }
}

/// How the velocities are laid out on the nodes.
enum Stagger {
    /// u and v on the same nodes.
    Collocated,
    /// A C-grid: u on `(eta_rho, xi_rho - 1)`, v on `(eta_rho - 1, xi_rho)`.
    CGrid,
}

/// A curvilinear file's velocities on its nodes (a C-grid's rho points), every frame, over
/// the file's whole horizontal extent, east/north where `angle` says how; with the nodes'
/// coordinates as the file gives them (degrees, or metres).
struct Nodes {
    un: String,
    vn: String,
    ul: Layout,
    nx: usize,
    ny: usize,
    xn: String,
    yn: String,
    cx: Vec<f64>,
    cy: Vec<f64>,
    geographic: bool,
    cgrid: bool,
    u: Vec<f64>,
    v: Vec<f64>,
    land_nodes: Vec<bool>,
    frames: usize,
    rotate: bool,
}

/// How u and v are placed (the same nodes, or a C-grid's staggered ones), the rho nodes'
/// `ny x nx` and their two dimensions' names.
fn stagger_of(
    un: &str,
    vn: &str,
    ul: &Layout,
    vl: &Layout,
) -> Result<(Stagger, usize, usize, [String; 2]), GridError> {
    let n = ul.dims.len();
    if vl.dims.len() != n {
        return Err(err(
            "current.grid.v",
            format!(
                "`{un}` has dimensions ({}) but `{vn}` has ({})",
                ul.dims.join(", "),
                vl.dims.join(", ")
            ),
        ));
    }
    let (uy, ux) = (ul.shape[n - 2] as usize, ul.shape[n - 1] as usize);
    let (vy, vx) = (vl.shape[n - 2] as usize, vl.shape[n - 1] as usize);
    // C-grid: rho has v's xi and u's eta (MODEL.md §17).
    if ul.dims == vl.dims {
        Ok((
            Stagger::Collocated,
            uy,
            ux,
            [ul.dims[n - 2].clone(), ul.dims[n - 1].clone()],
        ))
    } else if ux + 1 == vx && vy + 1 == uy && ul.dims[..n - 2] == vl.dims[..n - 2] {
        Ok((
            Stagger::CGrid,
            uy,
            vx,
            [ul.dims[n - 2].clone(), vl.dims[n - 1].clone()],
        ))
    } else {
        Err(err(
            "current.grid.v",
            format!(
                "`{un}` is on ({}) = {uy} x {ux} and `{vn}` on ({}) = {vy} x {vx}: neither the \
                 same nodes nor a C-grid (u on eta_rho x (xi_rho - 1), v on (eta_rho - 1) x \
                 xi_rho)",
                ul.dims[n - 2..].join(", "),
                vl.dims[n - 2..].join(", ")
            ),
        ))
    }
}

/// The level read (`depth_index` counts from the surface; s-levels count from the bottom,
/// MODEL.md §17), checked against the levels the file has.
fn level_index(ul: &Layout, depth_index: usize, depth_key: &str) -> Result<usize, GridError> {
    // s-levels count from the bottom; `depth_index` counts from the surface (§17).
    match ul.depth {
        Some(d) => {
            let levels = ul.shape[d] as usize;
            if depth_index >= levels {
                return Err(err(
                    depth_key,
                    format!(
                        "{} is out of range: `{}` has {levels} level{} (0..{})",
                        depth_index,
                        ul.dims[d],
                        if levels == 1 { "" } else { "s" },
                        levels - 1
                    ),
                ));
            }
            Ok(if ul.dims[d].starts_with("s_") {
                levels - 1 - depth_index
            } else {
                depth_index
            })
        }
        None => Ok(0),
    }
}

/// u and v on the rho nodes, every frame: as read where they are collocated; on a C-grid
/// averaged from the two neighbours on the interior, the outer ring left NaN (land).
fn to_rho(
    stagger: &Stagger,
    u_raw: &[f64],
    v_raw: &[f64],
    frames: usize,
    [ny, nx]: [usize; 2],
    [uy, ux]: [usize; 2],
    [vy, vx]: [usize; 2],
) -> (Vec<f64>, Vec<f64>) {
    let nodes = nx * ny;
    let (mut u, mut v) = (
        vec![f64::NAN; frames * nodes],
        vec![f64::NAN; frames * nodes],
    );
    match stagger {
        Stagger::Collocated => {
            u.copy_from_slice(u_raw);
            v.copy_from_slice(v_raw);
        }
        Stagger::CGrid => {
            // u_rho[j, i] = (u[j, i-1] + u[j, i]) / 2, v_rho[j, i] = (v[j-1, i] + v[j, i]) / 2 on
            // the interior; the outer ring stays NaN: land.
            for k in 0..frames {
                for j in 1..ny - 1 {
                    for i in 1..nx - 1 {
                        let a = k * uy * ux + j * ux;
                        let b = k * vy * vx;
                        let o = k * nodes + j * nx + i;
                        u[o] = 0.5 * (u_raw[a + i - 1] + u_raw[a + i]);
                        v[o] = 0.5 * (v_raw[b + (j - 1) * vx + i] + v_raw[b + j * vx + i]);
                    }
                }
            }
        }
    }
    (u, v)
}

/// The nodes of a curvilinear file or a C-grid; `None` for a rectilinear file.
fn nodes(
    file: &NcFile,
    u_name: Option<&str>,
    v_name: Option<&str>,
    depth_index: usize,
    depth_key: &str,
    member: Option<usize>,
) -> Result<Option<Nodes>, GridError> {
    let (un, vn) = velocity_names(file, u_name, v_name)?;
    let uvar = file
        .variable(&un)
        .map_err(|e| err("current.grid.u", e.to_string()))?;
    let vvar = file
        .variable(&vn)
        .map_err(|e| err("current.grid.v", e.to_string()))?;
    if placement(file, uvar, vvar) == Placement::Rectilinear {
        return Ok(None);
    }
    let ul = layout_of(file, uvar, member)?;
    let vl = layout_of(file, vvar, member)?;
    if ul.member.as_ref().map(|m| m.count) != vl.member.as_ref().map(|m| m.count) {
        return Err(err(
            format!("variable `{vn}`"),
            format!("has other members than `{un}` (MODEL.md §20)"),
        ));
    }
    let n = ul.dims.len();
    let (stagger, ny, nx, rho_dims) = stagger_of(&un, &vn, &ul, &vl)?;
    let (uy, ux) = (ul.shape[n - 2] as usize, ul.shape[n - 1] as usize);
    let (vy, vx) = (vl.shape[n - 2] as usize, vl.shape[n - 1] as usize);
    if nx < 3 || ny < 3 {
        return Err(err(
            format!("variable `{un}`"),
            format!("{ny} x {nx} nodes; a curvilinear grid needs at least 3 x 3"),
        ));
    }
    let depth_index = level_index(&ul, depth_index, depth_key)?;
    let dims = [rho_dims[0].as_str(), rho_dims[1].as_str()];
    let (xn, yn, geographic) = coordinates(file, uvar, dims, [ny, nx])?;
    let cx = read_2d(file, &xn, ny, nx)?;
    let cy = read_2d(file, &yn, ny, nx)?;
    if cx.iter().chain(&cy).any(|v| !v.is_finite()) {
        return Err(err(
            format!("variable `{xn}`"),
            "a node position is not a finite number",
        ));
    }
    // Values on rho points, every frame, the file's whole horizontal extent.
    let full = |lay: &Layout, var: &NcVariable, key: &str, x: usize, y: usize| {
        read_values(file, var, lay, depth_index, (0, x - 1), (0, y - 1), key)
    };
    let uv = full(&ul, uvar, "current.grid.u", ux, uy)?;
    let vv = full(&vl, vvar, "current.grid.v", vx, vy)?;
    let frames = uv.frames;
    let nodes = nx * ny;
    let (mut u, mut v) = to_rho(
        &stagger,
        &uv.data,
        &vv.data,
        frames,
        [ny, nx],
        [uy, ux],
        [vy, vx],
    );
    let mut land_nodes: Vec<bool> = (0..nodes)
        .map(|n| (0..frames).any(|k| u[k * nodes + n].is_nan() || v[k * nodes + n].is_nan()))
        .collect();
    if file.variable("mask_rho").is_ok() {
        let m = read_2d(file, "mask_rho", ny, nx)?;
        for (l, &mk) in land_nodes.iter_mut().zip(&m) {
            *l |= mk == 0.0 || mk.is_nan();
        }
    }
    // Grid-relative components to east/north by `angle` (radians, east to xi).
    let rotate = match stagger {
        Stagger::CGrid => true,
        Stagger::Collocated => !is_geographic_component(uvar) && file.variable("angle").is_ok(),
    };
    if rotate && file.variable("angle").is_ok() {
        let angle = read_2d(file, "angle", ny, nx)?;
        for k in 0..frames {
            for (n, &a) in angle.iter().enumerate() {
                let (s, c) = a.sin_cos();
                let o = k * nodes + n;
                let (ua, va) = (u[o], v[o]);
                u[o] = ua * c - va * s;
                v[o] = ua * s + va * c;
            }
        }
    }

    Ok(Some(Nodes {
        un,
        vn,
        ul,
        nx,
        ny,
        xn,
        yn,
        cx,
        cy,
        geographic,
        cgrid: matches!(stagger, Stagger::CGrid),
        u,
        v,
        land_nodes,
        frames,
        rotate,
    }))
}

/// The frames of a forecast in several files (MODEL.md §17) appended to `first`'s: the same
/// nodes, frames later file by file; the times of all of them, from `times` (the first
/// file's).
fn append_files(
    req: &GridRequest,
    hash: &mut sha2::Sha256,
    first: &mut Nodes,
    mut times: Option<(Vec<f64>, bool)>,
) -> Result<Option<(Vec<f64>, bool)>, GridError> {
    for (k, path) in req.files.iter().enumerate().skip(1) {
        let key = format!("current.grid.file[{k}]");
        let more = open(path, Some(&mut *hash))?;
        let same = nodes(
            &more,
            req.u.as_deref(),
            req.v.as_deref(),
            req.depth_index,
            "current.grid.depth_index",
            req.member,
        )?
        .filter(|m| {
            m.cx == first.cx
                && m.cy == first.cy
                && m.ul.dims == first.ul.dims
                && m.cgrid == first.cgrid
        });
        let Some(m) = same else {
            return Err(err(
                key,
                format!(
                    "`{}` is not on the grid of `{}` (the same nodes and dimensions)",
                    path.display(),
                    req.files[0].display()
                ),
            ));
        };
        first.frames += append_times(&key, &mut times, read_times(&more, &m.ul)?)?;
        first.u.extend(m.u);
        first.v.extend(m.v);
        for (l, more_land) in first.land_nodes.iter_mut().zip(m.land_nodes) {
            *l |= more_land;
        }
    }
    Ok(times)
}

/// Every node in the domain's frame, cells: MODEL.md §15's equirectangular frame for lon/lat
/// nodes, metres from `origin_xy` for projected ones.
fn nodes_in_cells(
    req: &GridRequest,
    geographic: bool,
    cx: &[f64],
    cy: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), GridError> {
    let cell = req.cell_size_m;
    if geographic {
        if req.origin_xy.is_some() {
            return Err(err(
                "domain.origin_xy",
                "a projected grid; this curvilinear grid is lon/lat, placed by \
                 domain.origin_lonlat",
            ));
        }
        let proj = local_frame(req)?;
        Ok(cx
            .iter()
            .zip(cy)
            .map(|(&lon, &lat)| {
                let c = proj.to_cells([lon, lat]);
                (c[0], c[1])
            })
            .unzip())
    } else {
        let [x0, y0] = req.origin_xy.unwrap_or([0.0, 0.0]);
        Ok(cx
            .iter()
            .zip(cy)
            .map(|(&x, &y)| ((x - x0) / cell, (y - y0) / cell))
            .unzip())
    }
}

/// The index window `(i0, i1, j0, j1)` of the cells that meet the domain `[0, w] x [0, h]`
/// (cells), one node of margin; an error naming `xn` when none does.
fn domain_window(
    x_cells: &[f64],
    y_cells: &[f64],
    [nx, ny]: [usize; 2],
    [w, h]: [f64; 2],
    xn: &str,
) -> Result<(usize, usize, usize, usize), GridError> {
    let (mut i0, mut i1, mut j0, mut j1) = (usize::MAX, 0, usize::MAX, 0);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let c = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i,
                (j + 1) * nx + i + 1,
            ];
            let (lx, hx) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &k| {
                (a.0.min(x_cells[k]), a.1.max(x_cells[k]))
            });
            let (ly, hy) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &k| {
                (a.0.min(y_cells[k]), a.1.max(y_cells[k]))
            });
            if hx >= 0.0 && lx <= w && hy >= 0.0 && ly <= h {
                (i0, i1, j0, j1) = (i0.min(i), i1.max(i + 1), j0.min(j), j1.max(j + 1));
            }
        }
    }
    if i0 == usize::MAX {
        return Err(err(
            format!("variable `{xn}`"),
            format!("no cell of the curvilinear grid meets the domain [0, {w}] x [0, {h}] cells"),
        ));
    }
    Ok((i0, i1, j0, j1))
}

/// Reads a curvilinear grid or a C-grid when the file holds one; `None` for a rectilinear
/// file, which `netcdf::read_rectilinear` then reads (`reader::read`).
pub(super) fn read_if_curvilinear(
    req: &GridRequest,
    file: &NcFile,
    hash: &mut sha2::Sha256,
) -> Result<Option<Grid>, GridError> {
    let Some(mut first) = nodes(
        file,
        req.u.as_deref(),
        req.v.as_deref(),
        req.depth_index,
        "current.grid.depth_index",
        req.member,
    )?
    else {
        return Ok(None);
    };
    let times = read_times(file, &first.ul)?;
    let times = append_files(req, hash, &mut first, times)?;
    let Nodes {
        un,
        vn,
        ul: _,
        nx,
        ny,
        xn,
        yn: _,
        cx,
        cy,
        geographic,
        cgrid: _,
        u,
        v,
        land_nodes,
        frames,
        rotate,
    } = first;
    let nodes = nx * ny;
    let (x_cells, y_cells) = nodes_in_cells(req, geographic, &cx, &cy)?;
    let (i0, i1, j0, j1) = domain_window(&x_cells, &y_cells, [nx, ny], req.extent, &xn)?;

    // Crop to the window.
    let (wx, wy) = (i1 - i0 + 1, j1 - j0 + 1);
    let window = Window {
        nx,
        nodes,
        cols: (i0, i1),
        rows: (j0, j1),
    };
    let mut u = window.crop(&u, frames);
    let mut v = window.crop(&v, frames);
    // Time as on any grid (§15, §17), and the frames the mission needs (read whole here: the
    // C-grid averaging is per frame, but the file is one).
    let (start, dated, times_s) = mission_start(req, times)?;
    let per_frame = wx * wy;
    let span = frame_span(&times_s, req.arrival_bound, |k| {
        let frame = k * per_frame..(k + 1) * per_frame;
        Ok(peak_speed(&u[frame.clone()], &v[frame]))
    })?;
    let held = span.start * per_frame..span.end * per_frame;
    u = u[held.clone()].to_vec();
    v = v[held].to_vec();
    let times_s = times_s[span.clone()].to_vec();
    let land_nodes = window.crop(&land_nodes, 1);
    super::grid::zero_at_land(&mut u, &mut v, &land_nodes);
    let land = super::grid::land_cells(&land_nodes, wx, wy);
    let curvi = Curvilinear::new(
        wx,
        wy,
        window.crop(&x_cells, 1),
        window.crop(&y_cells, 1),
        req.extent,
        [i0, j0],
    )
    .map_err(|m| err(format!("variable `{xn}`"), m))?;
    if let Some(p) = curvi.uncovered(req.extent) {
        return Err(err(
            format!("variable `{xn}`"),
            format!(
                "the curvilinear grid does not cover the domain: the point ({:.3}, {:.3}) cells \
                 is in none of its cells",
                p[0], p[1]
            ),
        ));
    }

    use sha2::Digest;
    let sha256 = super::netcdf::hex(&hash.clone().finalize());
    Ok(Some(Grid {
        origin: GridOrigin {
            files: req.files.clone(),
            sha256,
            u_variable: un,
            v_variable: vn,
            geographic,
            start_epoch: start,
            dated,
            mapping: None,
            origin_xy: req.origin_xy.unwrap_or([0.0, 0.0]),
            rotated: rotate,
        },
        xs: (0..wx).map(|i| i as f64).collect(),
        ys: (0..wy).map(|j| j as f64).collect(),
        times_s,
        u,
        v,
        land,
        land_nodes,
        clamp_to: req.extent,
        curvilinear: Some(curvi),
        frames_read: FramesRead::new(span.start, span.len(), frames),
    }))
}

/// `grid-info` on a curvilinear file or a C-grid; `None` for a rectilinear one.
pub(super) fn inspect(
    file: &NcFile,
    path: &std::path::Path,
    depth_index: usize,
    variables: &[String],
) -> Result<Option<GridInfo>, GridError> {
    let Some(n) = nodes(file, None, None, depth_index, "--depth-index", None)? else {
        return Ok(None);
    };
    let range = |a: &[f64]| {
        [
            a.iter().copied().fold(f64::INFINITY, f64::min),
            a.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ]
    };
    let peak =
        n.u.iter()
            .zip(&n.v)
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .map(|(a, b)| a.hypot(*b))
            .fold(0.0, f64::max);
    let place = if n.geographic {
        "lon/lat nodes: a scenario needs domain.origin_lonlat"
    } else {
        "x/y nodes in metres: domain.origin_xy places cell (0, 0)"
    };
    let layout = if n.cgrid {
        format!("ROMS/CROCO C-grid, averaged to its rho points, the outer ring land; {place}")
    } else {
        format!("curvilinear ({place})")
    };
    let components = if n.rotate {
        "along the grid's xi/eta: turned to east/north by `angle`"
    } else {
        "eastward/northward"
    };
    let times = read_times(file, &n.ul)?;
    let (lonlat_extent, sea_lonlat) = if n.geographic {
        let at = |(i, j): (usize, usize)| [n.cx[j * n.nx + i], n.cy[j * n.nx + i]];
        (
            Some([range(&n.cx), range(&n.cy)]),
            sea_nodes(&n.land_nodes, n.nx, n.ny)
                .into_iter()
                .map(at)
                .collect(),
        )
    } else {
        (None, Vec::new())
    };
    Ok(Some(GridInfo {
        lonlat_extent,
        sea_lonlat,
        file: path.display().to_string(),
        format: format!("{:?}", file.format()),
        variables: variables.to_vec(),
        u: n.un.clone(),
        v: n.vn.clone(),
        dimensions: n
            .ul
            .dims
            .iter()
            .zip(&n.ul.shape)
            .map(|(d, s)| format!("{d} = {s}"))
            .collect(),
        x_axis: n.xn.clone(),
        y_axis: n.yn.clone(),
        axis_units: if n.geographic {
            ["degrees_east".into(), "degrees_north".into()]
        } else {
            ["m".into(), "m".into()]
        },
        geographic: n.geographic,
        layout,
        curvilinear: true,
        mapping: None,
        components: components.to_owned(),
        x_range: range(&n.cx),
        y_range: range(&n.cy),
        nodes: [n.nx, n.ny],
        depth_levels: n.ul.depth.map(|d| n.ul.shape[d] as usize),
        members: n.ul.member.as_ref().map(|m| (m.name.clone(), m.count)),
        frames: n.frames,
        time_range: time_range(times),
        land_fraction: n.land_nodes.iter().filter(|&&l| l).count() as f64
            / n.land_nodes.len() as f64,
        peak_speed_mps: peak,
    }))
}
