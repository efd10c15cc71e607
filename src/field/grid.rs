//! A gridded current in the domain's frame (MODEL.md §15): node coordinates in cells, frame
//! times in seconds after the mission's start, velocities in m/s, land per grid cell.
//!
//! The file's own axes (lon/lat or projected metres) are converted to cells once when it is
//! read (`field::netcdf`). The projection is affine in each axis, so bilinear interpolation
//! in cells is bilinear interpolation in the file's axes, and the CPU and GPU evaluators
//! both work from these arrays. The WGSL twin of [`Grid::sample`] is `grid_sample` in
//! `shaders/evaluate.wgsl` (and its f32 port in `cpu/shader.rs`).

use std::path::PathBuf;

/// What a scenario's grid was read from, for reports, `grid-info` and result hashes.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOrigin {
    pub file: PathBuf,
    /// SHA-256 (hex) of the NetCDF file's bytes.
    pub sha256: String,
    pub u_variable: String,
    pub v_variable: String,
    /// `true` for lon/lat axes, `false` for projected metres.
    pub geographic: bool,
    /// Absolute time (s since 1970, UTC) of the mission's start, `t = 0`.
    pub start_epoch: f64,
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
}

impl Grid {
    pub fn nx(&self) -> usize {
        self.xs.len()
    }
    pub fn ny(&self) -> usize {
        self.ys.len()
    }
    pub fn frames(&self) -> usize {
        self.times_s.len()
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
        let i = axis.partition_point(|&a| a <= x).clamp(1, axis.len() - 1) - 1;
        (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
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
            return (n - 1, n - 1, 0.0);
        }
        let k = self.times_s.partition_point(|&a| a <= t_s) - 1;
        let w = (t_s - self.times_s[k]) / (self.times_s[k + 1] - self.times_s[k]);
        (k, k + 1, w)
    }

    /// Whether the point (cells) lies in a cell with a land corner, where the current is
    /// undefined. Does not depend on time.
    pub fn is_land(&self, p: [f64; 2]) -> bool {
        let (i, _, j, _) = self.cell(p);
        self.land[j * (self.nx() - 1) + i]
    }

    /// The cell holding `p` (cells), clamped to the domain: `(i, fx, j, fy)`.
    #[inline]
    fn cell(&self, p: [f64; 2]) -> (usize, f64, usize, f64) {
        let (i, fx) = Grid::locate(&self.xs, p[0].clamp(0.0, self.clamp_to[0]));
        let (j, fy) = Grid::locate(&self.ys, p[1].clamp(0.0, self.clamp_to[1]));
        (i, fx, j, fy)
    }

    /// How close `p` lies to the edge of a cell with a land corner, in fractions of its
    /// cell's width (MODEL.md §15's agreement exemption); infinite away from land.
    pub fn land_margin(&self, p: [f64; 2]) -> f64 {
        let (i, fx, j, fy) = self.cell(p);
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
        let (i, fx, j, fy) = self.cell(p);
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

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
                file: "test.nc".into(),
                sha256: String::new(),
                u_variable: "u".into(),
                v_variable: "v".into(),
                geographic: false,
                start_epoch: 0.0,
            },
            clamp_to: [xs[nx - 1], ys[ny - 1]],
            xs,
            ys,
            times_s: times.to_vec(),
            u,
            v,
            land: vec![false; (nx - 1) * (ny - 1)],
            land_nodes: vec![false; nx * ny],
        }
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

    /// The open test scenario (100 x 100 cells, S = (1, 1), D = (60, 80), 5 m/s) with the
    /// grid `g` as its current and a straight path.
    fn timed(g: Grid, background: [f64; 2]) -> (f64, crate::Evaluation) {
        use crate::testkit::{open_scenario, straight_control_points};
        let mut s = open_scenario(4);
        s.current.background_mps = background;
        s.current.grid = Some(std::sync::Arc::new(g));
        let ctx = crate::cpu::Context::new(&s);
        let e = crate::cpu::trace(&ctx, &straight_control_points(&s)).evaluation;
        (s.straight_distance_m(), e)
    }

    #[test]
    fn a_uniform_grid_is_a_background_current() {
        // 0.8 m/s along S -> D (direction (59, 79) / 98.6) and 0.3 across it.
        let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
        let c = [0.8 * d[0] + 0.3 * d[1], 0.8 * d[1] - 0.3 * d[0]];
        let (l, on_grid) = timed(analytic(11, 11, 10.0, &[0.0], |_, _, _| c), [0.0, 0.0]);
        let (_, as_background) = timed(analytic(11, 11, 10.0, &[0.0], |_, _, _| [0.0; 2]), c);
        // Ground speed 0.8 + sqrt(25 - 0.09): the §4 solve, by hand.
        let want = l / (0.8 + (25.0f64 - 0.09).sqrt());
        let (a, b) = (on_grid.cost_s, as_background.cost_s);
        assert!(
            (a - want).abs() < 1e-9 * want && (b - want).abs() < 1e-9 * want,
            "{a} {b} {want}"
        );
    }

    #[test]
    fn a_grid_sampled_from_a_lamb_field_times_like_the_vortices() {
        use crate::field::{CurrentSource, Vortex};
        let vortices = CurrentSource {
            background_mps: [0.0, 0.0],
            vortices: vec![
                Vortex {
                    center: [30.0, 45.0],
                    strength: 15.0,
                    radius: 4.0,
                },
                Vortex {
                    center: [45.0, 50.0],
                    strength: -12.0,
                    radius: 5.0,
                },
            ],
            grid: None,
        };
        let g = analytic(401, 401, 0.25, &[0.0], |x, y, _| {
            vortices.velocity_direct([x, y])
        });
        let (_, gridded) = timed(g, [0.0, 0.0]);
        let mut s = crate::testkit::open_scenario(4);
        s.current = vortices;
        let ctx = crate::cpu::Context::new(&s);
        let direct = crate::cpu::trace(&ctx, &crate::testkit::straight_control_points(&s));
        let (a, b) = (gridded.cost_s, direct.evaluation.cost_s);
        // Bilinear interpolation at a quarter cell against a vortex of radius 4 cells.
        assert!((a - b).abs() < 2e-4 * b && a != b, "{a} vs {b}");
    }

    #[test]
    fn a_current_growing_in_time_gives_the_ode_solution() {
        // u = k t along S -> D, linear between frames at 0 and 40,000 s (exact in time):
        // ds/dt = V + k t, so l = V T + k T^2 / 2 and T = (-V + sqrt(V^2 + 2 k l)) / k.
        let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
        let k = 1e-4; // m/s per second: 2 m/s after 20,000 s
        let g = analytic(11, 11, 10.0, &[0.0, 40_000.0], |_, _, t| {
            [k * t * d[0], k * t * d[1]]
        });
        assert!(!g.is_steady());
        let (l, e) = timed(g, [0.0, 0.0]);
        let v = 5.0f64;
        let want = (-v + (v * v + 2.0 * k * l).sqrt()) / k;
        // Each segment takes the current at its start time (MODEL.md §15): first order in
        // the segment time, about 1e-3 of the whole over 1153 segments.
        let got = e.cost_s;
        assert!(got > want && (got - want) < 2e-3 * want, "{got} vs {want}");
    }

    #[test]
    fn land_on_the_route_is_the_first_reason() {
        let mut g = analytic(11, 11, 10.0, &[0.0], |_, _, _| [0.0, 0.0]);
        // Cell (3, 4) covers x 30..40, y 40..50: on the straight line S -> D.
        g.land[4 * 10 + 3] = true;
        let (_, e) = timed(g, [9.0, 0.0]); // also too strong everywhere
        assert_eq!(e.failure, Some(crate::evaluate::Failure::Land));
        assert_eq!(e.travel_time_s, None);
    }
}
