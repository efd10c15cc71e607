//! A gridded current in the domain's frame (MODEL.md §15): node coordinates in cells, frame
//! times in seconds after the mission's start, velocities in m/s, land per grid cell.
//!
//! The file's own axes (lon/lat or projected metres) are converted to cells once when it is
//! read (`field::netcdf`). The projection is affine in each axis, so bilinear interpolation
//! in cells is bilinear interpolation in the file's axes, and the CPU and GPU evaluators
//! both work from these arrays. The WGSL twin of [`Grid::sample`] is `grid_sample` in
//! `shaders/evaluate.wgsl` (and its f32 port, `evaluation::gpu::evaluate_wgsl`).

use std::path::PathBuf;

use super::curvilinear::Curvilinear;

/// What a scenario's grid was read from, for reports, `grid-info` and result hashes.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOrigin {
    /// The file, or the files of a forecast in several, in time order.
    pub files: Vec<PathBuf>,
    /// SHA-256 (hex) of the NetCDF file's bytes (the files' bytes one after another).
    pub sha256: String,
    pub u_variable: String,
    pub v_variable: String,
    /// `true` for lon/lat axes, `false` for projected metres.
    pub geographic: bool,
    /// Absolute time (s since 1970, UTC) of the mission's start, `t = 0`; on an undated
    /// axis, seconds on that axis.
    pub start_epoch: f64,
    /// Whether the time axis has a date (`UNIT since DATE`); plain seconds have none.
    pub dated: bool,
    /// The projected grid's CF `grid_mapping` (MODEL.md §17), where it has one.
    pub mapping: Option<crate::model::mapping::Mapping>,
    /// Where cell (0, 0) is on a projected grid's axes, metres (`domain.origin_xy`, or the
    /// projection of `domain.origin_lonlat` through the mapping).
    pub origin_xy: [f64; 2],
    /// Whether the file's eastward/northward components were rotated onto the grid's X/Y.
    pub rotated: bool,
}

/// A rectilinear grid of velocities over time, in the domain's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub origin: GridOrigin,
    /// Node x coordinates, cells, strictly increasing, at least 2.
    pub xs: Vec<f64>,
    /// Node y coordinates, cells, strictly increasing, at least 2.
    pub ys: Vec<f64>,
    /// Frame times, seconds after the mission's start, strictly increasing, at least 1.
    pub times_s: Vec<f64>,
    /// East velocity, m/s, `[frame][j][i]` (row `j` along y); 0 at land nodes.
    pub u: Vec<f64>,
    /// North velocity, m/s, same layout.
    pub v: Vec<f64>,
    /// Per grid cell `[j][i]` (`(ny - 1) x (nx - 1)`): whether a corner is a land node.
    pub land: Vec<bool>,
    /// Whether each node is land, `[j][i]`: for figures and `grid-info`.
    pub land_nodes: Vec<bool>,
    /// Points are clamped to this rectangle (the domain, cells) before they are looked up:
    /// a path that leaves the domain still has a current (and a travel time, §14).
    pub clamp_to: [f64; 2],
    /// A curvilinear grid's nodes and index (MODEL.md §17); `xs` and `ys` are then the
    /// node indices `0, 1, ...` and a point's cell is found by [`Curvilinear::locate`].
    pub curvilinear: Option<Curvilinear>,
    /// Which of the files' frames were read (MODEL.md §17).
    pub frames_read: FramesRead,
}

/// Which frames of the files a grid holds: a contiguous run from the last at or before the
/// start, through the first past the arrival bound or to the last (`netcdf::ArrivalBound`).
/// A lookup after the last frame read while later ones were left unread is recorded, so a
/// caller whose paths the bound does not cover (the graph baseline's, a mission's) can tell
/// that it needed them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FramesRead {
    /// Index in the files' series of the first frame held.
    pub first: usize,
    /// Frames in the files, all of them.
    pub in_files: usize,
    /// Whether frames after the last one held were left unread.
    pub cut_after: bool,
    passed: PassedFlag,
}

impl FramesRead {
    pub fn new(first: usize, held: usize, in_files: usize) -> FramesRead {
        FramesRead {
            first,
            in_files,
            cut_after: first + held < in_files,
            passed: PassedFlag::default(),
        }
    }

    /// Every frame of the files (a grid made in code).
    pub fn all(frames: usize) -> FramesRead {
        FramesRead::new(0, frames, frames)
    }
}

/// Set once a lookup asks for a time after the last frame held; compares equal always (a
/// record of use, not of what the grid is).
#[derive(Debug, Default)]
struct PassedFlag(std::sync::atomic::AtomicBool);

impl Clone for PassedFlag {
    fn clone(&self) -> Self {
        PassedFlag(std::sync::atomic::AtomicBool::new(self.get()))
    }
}

impl PartialEq for PassedFlag {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl PassedFlag {
    fn get(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// What of a run from `t = 0` to its arrival a time-varying forecast's frames do not cover:
/// there the nearest frame is held (MODEL.md §15), which a user must be told, since the
/// answer then rests on a current the model never forecast for that time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Coverage {
    /// The forecast's first and last frames: UTC times, or seconds on an undated axis.
    pub first_frame: String,
    pub last_frame: String,
    /// How long before the first frame the run starts, s (0 when it does not).
    pub held_before_s: f64,
    /// How long after the last frame the run arrives, s (0 when it does not).
    pub held_after_s: f64,
}

impl Coverage {
    /// The warnings to print, one per side held.
    pub fn warnings(&self, what: &str) -> Vec<String> {
        let mut out = Vec::new();
        if self.held_before_s > 0.0 {
            out.push(format!(
                "{what} starts {} ({:.0} s) before the forecast's first frame ({}): its \
                 current is held until then (MODEL.md §15)",
                crate::output::hms(self.held_before_s),
                self.held_before_s,
                self.first_frame
            ));
        }
        if self.held_after_s > 0.0 {
            out.push(format!(
                "{what} runs {} ({:.0} s) past the forecast's last frame ({}): its current \
                 is held for that long (MODEL.md §15)",
                crate::output::hms(self.held_after_s),
                self.held_after_s,
                self.last_frame
            ));
        }
        out
    }
}

impl Grid {
    /// What a run of `duration_s` from the mission's start leaves uncovered; `None` on a
    /// steady grid (one frame, held by definition) or when every instant is covered. Only
    /// the files' own first and last frames count: frames left unread around a window
    /// (`frames_read`) still cover.
    pub fn coverage(&self, duration_s: f64) -> Option<Coverage> {
        let (first, last) = (*self.times_s.first()?, *self.times_s.last()?);
        if self.times_s.len() < 2 || !duration_s.is_finite() {
            return None;
        }
        let fr = &self.frames_read;
        let before = if fr.first == 0 { first.max(0.0) } else { 0.0 };
        let after = if fr.cut_after {
            0.0
        } else {
            (duration_s - last).max(0.0)
        };
        if before == 0.0 && after == 0.0 {
            return None;
        }
        let name = |t: f64| {
            let at = self.origin.start_epoch + t;
            if self.origin.dated {
                super::cftime::format(at)
            } else {
                format!("{at} s on the file's time axis")
            }
        };
        Some(Coverage {
            first_frame: name(first),
            last_frame: name(last),
            held_before_s: before,
            held_after_s: after,
        })
    }

    pub fn nx(&self) -> usize {
        self.xs.len()
    }
    pub fn ny(&self) -> usize {
        self.ys.len()
    }
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }

    /// Whether a lookup has asked for a time after the last frame read while later frames
    /// were left unread: a time computed from this grid may then differ from one on all of
    /// them.
    pub fn passed_frames_read(&self) -> bool {
        self.frames_read.passed.get()
    }

    /// One frame or none over time: the current does not depend on when a point is reached.
    pub fn is_steady(&self) -> bool {
        self.frames() == 1
    }

    /// The largest node speed: bilinear and linear interpolation form convex combinations
    /// of node vectors, so no interpolated current is faster.
    pub fn peak_speed_mps(&self) -> f64 {
        self.u
            .iter()
            .zip(&self.v)
            .map(|(u, v)| u.hypot(*v))
            .fold(0.0, f64::max)
    }

    /// The cell holding coordinate `x` on `axis`: the one above and to the right of a node
    /// it lies on, the last one on the last node (MODEL.md §15), and the fraction across it.
    #[inline]
    fn locate(axis: &[f64], x: f64) -> (usize, f64) {
        let i = Grid::cell_index(axis, x);
        (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
    }

    /// [`Grid::locate`]'s cell: the last node at or below `x`, clamped to `0..=n - 2`. Found
    /// where a uniform axis would put it and checked against the nodes there (a step or two
    /// either way on a nearly uniform axis), else by bisection: the same index either way,
    /// in O(1) on the uniform axes of most model grids (the bisection was 60 % of a
    /// lookup on NorKyst-800's 400 x 250 nodes).
    #[inline]
    fn cell_index(axis: &[f64], x: f64) -> usize {
        let n = axis.len();
        let (a0, a1) = (axis[0], axis[n - 1]);
        let g = (x - a0) / (a1 - a0) * (n - 1) as f64;
        // Inside `[a0, a1)` (NaN fails the test) the answer is the unique `i <= n - 2` with
        // `axis[i] <= x < axis[i + 1]`.
        if g >= 0.0 && g < (n - 1) as f64 && x >= a0 && x < a1 {
            let mut i = (g as usize).min(n - 2);
            for _ in 0..4 {
                if axis[i] > x {
                    i -= 1;
                } else if axis[i + 1] <= x {
                    i += 1;
                } else {
                    return i;
                }
            }
        }
        axis.partition_point(|&a| a <= x).clamp(1, n - 1) - 1
    }

    /// The frame pair bracketing `t_s` and the weight of the later one; the nearest frame
    /// holds before the first and after the last.
    #[inline]
    pub fn bracket(&self, t_s: f64) -> (usize, usize, f64) {
        let n = self.times_s.len();
        if n == 1 || t_s <= self.times_s[0] {
            return (0, 0, 0.0);
        }
        if t_s >= self.times_s[n - 1] {
            if self.frames_read.cut_after && t_s > self.times_s[n - 1] {
                (self.frames_read.passed.0).store(true, std::sync::atomic::Ordering::Relaxed);
            }
            return (n - 1, n - 1, 0.0);
        }
        // Strictly between the first and the last frame: the bisection's index, found in O(1)
        // on the evenly spaced frames of most forecasts.
        let k = Grid::cell_index(&self.times_s, t_s);
        let w = (t_s - self.times_s[k]) / (self.times_s[k + 1] - self.times_s[k]);
        (k, k + 1, w)
    }

    /// Whether the point (cells) lies in a cell with a land corner, where the current is
    /// undefined. Does not depend on time.
    /// A point no curvilinear cell holds (outside the grid) counts as land: it has no current.
    pub fn is_land(&self, p: [f64; 2]) -> bool {
        self.cell(p)
            .is_none_or(|(i, _, j, _)| self.land[j * (self.nx() - 1) + i])
    }

    /// The cell holding `p` (cells), clamped to the domain: `(i, fx, j, fy)`; `None` only on
    /// a curvilinear grid, outside it.
    #[inline]
    fn cell(&self, p: [f64; 2]) -> Option<(usize, f64, usize, f64)> {
        let q = [
            p[0].clamp(0.0, self.clamp_to[0]),
            p[1].clamp(0.0, self.clamp_to[1]),
        ];
        if let Some(c) = &self.curvilinear {
            return c.locate(q);
        }
        let (i, fx) = Grid::locate(&self.xs, q[0]);
        let (j, fy) = Grid::locate(&self.ys, q[1]);
        Some((i, fx, j, fy))
    }

    /// How close `p` lies to the edge of a cell with a land corner, in fractions of its
    /// cell's width (MODEL.md §15's agreement exemption); infinite away from land.
    pub fn land_margin(&self, p: [f64; 2]) -> f64 {
        let Some((i, fx, j, fy)) = self.cell(p) else {
            return 0.0;
        };
        let (cx, cy) = (self.nx() - 1, self.ny() - 1);
        let near_land = (j.saturating_sub(1)..=(j + 1).min(cy - 1))
            .any(|b| (i.saturating_sub(1)..=(i + 1).min(cx - 1)).any(|a| self.land[b * cx + a]));
        if near_land {
            fx.min(1.0 - fx).min(fy).min(1.0 - fy).abs()
        } else {
            f64::INFINITY
        }
    }

    /// The grid's current at `p` (cells) at `t_s`, bilinear in space and linear in time;
    /// `None` over land.
    #[inline]
    pub fn sample(&self, t_s: f64, p: [f64; 2]) -> Option<[f64; 2]> {
        self.sample_in(t_s, self.cell(p)?)
    }

    /// Where [`Grid::sample_in`] looks `p` up: its cell and the fractions across it (`None`
    /// outside a curvilinear grid). The same at every time, so a caller sampling one point
    /// at many times locates it once.
    #[inline]
    pub fn locate_point(&self, p: [f64; 2]) -> Option<(usize, f64, usize, f64)> {
        self.cell(p)
    }

    /// [`Grid::sample`] at a point already located (`cell`, from [`Grid::locate_point`]).
    #[inline]
    pub fn sample_in(&self, t_s: f64, cell: (usize, f64, usize, f64)) -> Option<[f64; 2]> {
        let (i, fx, j, fy) = cell;
        let nx = self.nx();
        if self.land[j * (nx - 1) + i] {
            return None;
        }
        let (k0, k1, w) = self.bracket(t_s);
        let node = self.nx() * self.ny();
        let at = |k: usize, a: &[f64]| {
            let b = k * node + j * nx + i;
            let (v00, v10, v01, v11) = (a[b], a[b + 1], a[b + nx], a[b + nx + 1]);
            (1.0 - fy) * ((1.0 - fx) * v00 + fx * v10) + fy * ((1.0 - fx) * v01 + fx * v11)
        };
        let u0 = at(k0, &self.u);
        let v0 = at(k0, &self.v);
        if k0 == k1 {
            return Some([u0, v0]);
        }
        let (u1, v1) = (at(k1, &self.u), at(k1, &self.v));
        Some([(1.0 - w) * u0 + w * u1, (1.0 - w) * v0 + w * v1])
    }
}

/// Whether node `(i, j)` of an `nx x ny` lattice and its eight neighbours are all `true` in
/// `mask` (`[j][i]`); never on the lattice's edge. What "open water" means where a point
/// near the node must still have a current (MODEL.md §15: every corner of its cell).
pub fn surrounded(mask: &[bool], nx: usize, ny: usize, i: usize, j: usize) -> bool {
    i > 0
        && j > 0
        && i + 1 < nx
        && j + 1 < ny
        && (j - 1..=j + 1).all(|b| (i - 1..=i + 1).all(|a| mask[b * nx + a]))
}

/// Land per grid cell of an `nx x ny` node lattice: a cell is land when a corner is
/// (MODEL.md §15).
pub fn land_cells(land_nodes: &[bool], nx: usize, ny: usize) -> Vec<bool> {
    let mut land = vec![false; (nx - 1) * (ny - 1)];
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let at = |a: usize, b: usize| land_nodes[(j + b) * nx + i + a];
            land[j * (nx - 1) + i] = at(0, 0) || at(1, 0) || at(0, 1) || at(1, 1);
        }
    }
    land
}

/// Zero velocity at land nodes in every frame (`u`, `v` are `[frame][node]`): what a land
/// node holds, so that no NaN reaches an interpolation.
pub fn zero_at_land(u: &mut [f64], v: &mut [f64], land_nodes: &[bool]) {
    let n = land_nodes.len();
    for (fu, fv) in u.chunks_mut(n).zip(v.chunks_mut(n)) {
        for (k, _) in land_nodes.iter().enumerate().filter(|(_, l)| **l) {
            fu[k] = 0.0;
            fv[k] = 0.0;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn the_cell_index_is_the_bisections_on_every_axis() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let slow =
            |axis: &[f64], x: f64| axis.partition_point(|&a| a <= x).clamp(1, axis.len() - 1) - 1;
        for case in 0..300 {
            let n = 2 + case % 37;
            // Uniform, nearly uniform (a rounded lon/lat axis), and far from uniform.
            let axis: Vec<f64> = match case % 3 {
                0 => (0..n).map(|i| -3.5 + 0.7 * i as f64).collect(),
                1 => (0..n)
                    .map(|i| 0.125 * i as f64 + rng.random_range(-1e-9..1e-9))
                    .collect(),
                _ => {
                    let mut a = vec![rng.random_range(-5.0..5.0)];
                    for _ in 1..n {
                        a.push(a[a.len() - 1] + rng.random_range(1e-3..3.0f64).powi(3));
                    }
                    a
                }
            };
            let (lo, hi) = (axis[0], axis[n - 1]);
            let mut xs: Vec<f64> = (0..200)
                .map(|_| rng.random_range(lo - 1.0..hi + 1.0))
                .collect();
            xs.extend(axis.iter().copied());
            xs.extend(axis.iter().map(|a| a.next_up()));
            xs.extend(axis.iter().map(|a| a.next_down()));
            xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
            for x in xs {
                assert_eq!(
                    Grid::cell_index(&axis, x),
                    slow(&axis, x),
                    "case {case}, x {x}"
                );
            }
        }
    }

    /// A grid of `nx x ny` nodes spaced `h` cells from (0, 0), frames at `times`, with the
    /// velocity `f(x, y, t)` at each node.
    pub fn analytic(
        nx: usize,
        ny: usize,
        h: f64,
        times: &[f64],
        f: impl Fn(f64, f64, f64) -> [f64; 2],
    ) -> Grid {
        let xs: Vec<f64> = (0..nx).map(|i| i as f64 * h).collect();
        let ys: Vec<f64> = (0..ny).map(|j| j as f64 * h).collect();
        let (mut u, mut v) = (Vec::new(), Vec::new());
        for &t in times {
            for &y in &ys {
                for &x in &xs {
                    let c = f(x, y, t);
                    u.push(c[0]);
                    v.push(c[1]);
                }
            }
        }
        Grid {
            origin: GridOrigin {
                files: vec!["test.nc".into()],
                sha256: String::new(),
                u_variable: "u".into(),
                v_variable: "v".into(),
                geographic: false,
                start_epoch: 0.0,
                dated: true,
                mapping: None,
                origin_xy: [0.0, 0.0],
                rotated: false,
            },
            clamp_to: [xs[nx - 1], ys[ny - 1]],
            xs,
            ys,
            times_s: times.to_vec(),
            u,
            v,
            land: vec![false; (nx - 1) * (ny - 1)],
            land_nodes: vec![false; nx * ny],
            curvilinear: None,
            frames_read: FramesRead::all(times.len()),
        }
    }

    #[test]
    fn coverage_counts_only_the_files_own_ends_and_never_a_steady_grid() {
        let steady = analytic(3, 3, 1.0, &[0.0], |_, _, _| [0.1, 0.0]);
        assert_eq!(steady.coverage(1e6), None);
        let mut g = analytic(3, 3, 1.0, &[100.0, 200.0], |_, _, _| [0.1, 0.0]);
        let c = g.coverage(250.0).unwrap();
        assert_eq!((c.held_before_s, c.held_after_s), (100.0, 50.0));
        assert_eq!(g.coverage(f64::NAN), None);
        // A window of the files' frames: the ones left unread before and after still cover.
        g.frames_read.first = 2;
        g.frames_read.cut_after = true;
        assert_eq!(g.coverage(250.0), None);
        // Undated axes name the frame in the axis's seconds.
        g.origin.dated = false;
        g.frames_read = FramesRead::all(2);
        let c = g.coverage(150.0).unwrap();
        assert_eq!(c.first_frame, "100 s on the file's time axis");
    }

    #[test]
    fn bilinear_reproduces_a_bilinear_field_and_nodes_exactly() {
        // u = 1 + 0.1 x + 0.02 y + 0.003 x y is bilinear, so interpolation is exact.
        let f = |x: f64, y: f64, _t: f64| [1.0 + 0.1 * x + 0.02 * y + 0.003 * x * y, -0.5];
        let g = analytic(5, 4, 2.5, &[0.0], f);
        for p in [[0.0, 0.0], [1.3, 2.2], [9.99, 7.5], [10.0, 7.5], [5.0, 5.0]] {
            let c = g.sample(0.0, p).unwrap();
            assert!((c[0] - f(p[0], p[1], 0.0)[0]).abs() < 1e-12, "{p:?}");
            assert_eq!(c[1], -0.5);
        }
        // Outside the domain rectangle the nearest domain point's current holds.
        assert_eq!(g.sample(0.0, [-3.0, 2.0]), g.sample(0.0, [0.0, 2.0]));
    }

    #[test]
    fn linear_in_time_with_nearest_frame_outside() {
        let g = analytic(2, 2, 10.0, &[0.0, 3600.0], |_, _, t| [t / 3600.0, 0.0]);
        assert_eq!(g.sample(900.0, [5.0, 5.0]).unwrap()[0], 0.25);
        assert_eq!(g.sample(-5.0, [5.0, 5.0]).unwrap()[0], 0.0);
        assert_eq!(g.sample(1e6, [5.0, 5.0]).unwrap()[0], 1.0);
        assert!(!g.is_steady());
    }

    #[test]
    fn a_land_corner_makes_the_cell_undefined_and_only_that_cell() {
        let mut g = analytic(3, 2, 1.0, &[0.0], |_, _, _| [0.2, 0.1]);
        // Node (2, 0) is land: cell 1 (x in [1, 2]) has it as a corner, cell 0 does not.
        g.land = vec![false, true];
        assert!(g.sample(0.0, [1.5, 0.5]).is_none() && g.is_land([1.5, 0.5]));
        assert!(g.sample(0.0, [0.5, 0.5]).is_some());
        // A point on the interior node x = 1 belongs to the cell to its right.
        assert!(g.sample(0.0, [1.0, 0.5]).is_none());
    }
}
