//! The current field: superposed Lamb vortices plus a uniform background (MODEL.md §2),
//! plus a gridded, possibly time-varying current read from NetCDF (MODEL.md §15).
//!
//! Two types, one door. A scenario holds a [`CurrentSource`]: the field as data, which the
//! GPU packs into buffers (`gpu::pack`) and a figure or a report can describe. Every CPU
//! consumer (the evaluator, the graph baseline, the plots) asks it for a [`CurrentField`],
//! the evaluation interface: currents at many points at one time, whether the field is
//! steady, where it is undefined (land), and a bound on its speed. Positions are in cells,
//! velocities in m/s, times in seconds after the mission's start.

pub mod cftime;
mod cgrid;
pub mod curvilinear;
pub mod ensemble;
pub mod expansion;
pub mod grid;
pub mod levels;
pub mod netcdf;
pub mod reader;
pub mod sigma;
pub mod vortex;

use std::sync::Arc;

pub use grid::Grid;
pub use vortex::{EXP_CUTOFF, VortexField};

/// One Lamb vortex, as in the scenario file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vortex {
    /// Centre, cells.
    pub center: [f64; 2],
    /// `eta`.
    pub strength: f64,
    /// `zeta`, cells.
    pub radius: f64,
}

/// The current of a scenario as data: uniform background plus vortices (MODEL.md §2), plus
/// an optional grid (MODEL.md §15), all added.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CurrentSource {
    pub background_mps: [f64; 2],
    pub vortices: Vec<Vortex>,
    /// Shared, since a forecast may hold megabytes and scenarios are cloned freely.
    pub grid: Option<Arc<Grid>>,
    /// A 3-D scenario's grid, every depth level (MODEL.md §19); `grid` is then its first
    /// level, for what a grid says besides its values (origin, frames, files).
    pub levels: Option<Arc<levels::Levels>>,
    /// An ensemble's members (MODEL.md §20), each a grid on `grid`'s nodes and frames;
    /// `grid` is then their mean, for what sees one current (seeds, figures).
    pub members: Option<Arc<Vec<Arc<Grid>>>>,
    /// A 3-D ensemble's members, every depth level of each (MODEL.md §19, §20): `members`
    /// then holds each one's first level and `levels` their mean.
    pub member_levels: Option<Arc<Vec<Arc<levels::Levels>>>>,
}

impl CurrentSource {
    /// The field every CPU consumer evaluates: one per evaluator context, shared by the
    /// CPU fallback of a GPU run, so both backends see the same source.
    pub fn field(&self) -> Arc<dyn CurrentField> {
        match &self.grid {
            None => Arc::new(VortexField::new(self)),
            Some(g) => Arc::new(GriddedField {
                vortices: VortexField::new(self),
                has_land: g.land.iter().any(|&l| l),
                speed_bound: VortexField::new(self).speed_bound + g.peak_speed_mps(),
                grid: g.clone(),
            }),
        }
    }

    /// What one lookup of this current costs, in vortex terms (~1 ns each on one core):
    /// what the `auto` preset sizes its budget by. A grid's bilinear lookup (two bisections,
    /// eight loads) counts as 16, 24 when it varies in time (the segments are then timed one
    /// after another): measured, 30 ns a segment on the double-gyre scenario. That is light
    /// for long forecasts: on 2026-12-24 (`asdplan bench --backend cpu --pop 2000`) the
    /// double gyre and the eddy forecast ran 1.1-1.3e7 segments/s on two cores, about 60
    /// terms a lookup, and NorKyst-800's 3-frame z-level file 2.0e7 in a search; at 60 that
    /// file's plan lost 2.3 % with its budget halved, so the 24 stays, and on a time-varying
    /// 2-D scenario the level set's work comes off the budget instead. A curvilinear
    /// grid's lookup (a bucket's candidate quadrilaterals, each an inverse bilinear solve)
    /// costs three times as much: measured (`asdplan bench --backend cpu --pop 2000`),
    /// 6.0e6 segments/s on the curvilinear and croco fixtures against 1.6-1.9e7 on the
    /// rectilinear ones of the same size and frames.
    pub fn lookup_terms(&self) -> usize {
        let grid = match &self.grid {
            None => 0,
            Some(g) => {
                let rectilinear = if g.is_steady() { 16 } else { 24 };
                match g.curvilinear {
                    Some(_) => 3 * rectilinear,
                    None => rectilinear,
                }
            }
        };
        self.vortices.len() + grid
    }

    /// Whether the current is the same at every time (only a grid of several frames is not).
    pub fn is_steady(&self) -> bool {
        self.grid.as_ref().is_none_or(|g| g.is_steady())
    }
}

/// The evaluation interface of a current field, asked for many points at once so that an
/// implementation can vectorise over them.
pub trait CurrentField: Send + Sync {
    /// Writes the current at `(xs[i], ys[i])` (cells) at `t_s` seconds after the mission's
    /// start into `(u[i], v[i])` (m/s, east/north). All four slices have the same length.
    fn velocities(&self, t_s: f64, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]);

    /// Whether [`CurrentField::velocities`] ignores the time. A consumer may then take all
    /// of a path's currents before its arrival times (the evaluator's batched stage, the
    /// shader's parallel segments, the lattice's edge times computed once).
    fn is_steady(&self) -> bool;

    /// The time (s) after which [`CurrentField::velocities`] no longer changes: a forecast's
    /// last frame, which holds after it (MODEL.md §15); `-inf` for a steady field, `+inf`
    /// where no such time is known. A walk past it may take a point's current once for
    /// every later time.
    fn held_after_s(&self) -> f64 {
        if self.is_steady() {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    }

    /// An upper bound on the current's speed anywhere, at any time (m/s): the graph
    /// baseline's admissible heuristic divides by `V + bound`.
    fn speed_bound_mps(&self) -> f64;

    /// Whether the current is undefined (land, MODEL.md §15) at `p`, at every time. Where
    /// it is, [`CurrentField::velocities`] writes NaN.
    fn is_land(&self, _p: [f64; 2]) -> bool {
        false
    }

    /// Whether [`CurrentField::is_land`] can ever be true, so that consumers skip the test.
    fn has_land(&self) -> bool {
        false
    }

    /// How close `p` is to where land begins, in grid cell widths (infinite without land):
    /// where the f32 and f64 evaluators may disagree on land (MODEL.md §15).
    fn land_margin(&self, _p: [f64; 2]) -> f64 {
        f64::INFINITY
    }

    /// [`CurrentField::velocities`] at the same points at each of `times`, frame `k`'s into
    /// `u[k n..(k + 1) n]` (`n` points): what the level set takes at every node for every
    /// frame. A grid locates each point once for all the times.
    fn velocities_at_times(
        &self,
        times: &[f64],
        xs: &[f64],
        ys: &[f64],
        u: &mut [f64],
        v: &mut [f64],
    ) {
        let n = xs.len();
        for (k, &t) in times.iter().enumerate() {
            let r = k * n..(k + 1) * n;
            self.velocities(t, xs, ys, &mut u[r.clone()], &mut v[r]);
        }
    }

    /// The current at `p` at `t`, then, where `next` gives a second time for it, at that
    /// time: MODEL.md §15's predictor step looks twice at one point, and a grid locates
    /// the point once for both looks.
    fn velocity_then(
        &self,
        t: f64,
        p: [f64; 2],
        next: &mut dyn FnMut([f64; 2]) -> Option<f64>,
    ) -> ([f64; 2], Option<[f64; 2]>) {
        let first = self.velocity(t, p);
        let second = next(first).map(|t2| self.velocity(t2, p));
        (first, second)
    }

    /// The current at one point; a convenience for diagnostics and tests, not the hot loop.
    fn velocity(&self, t_s: f64, p: [f64; 2]) -> [f64; 2] {
        let (mut u, mut v) = ([0.0], [0.0]);
        self.velocities(t_s, &[p[0]], &[p[1]], &mut u, &mut v);
        [u[0], v[0]]
    }
}

/// Below this `r^2` (cells^2) a vortex contributes nothing: the limit of the formula at its
/// centre (MODEL.md §2).
pub const R2_EPS: f64 = 1e-12;

impl CurrentSource {
    /// The formula of MODEL.md §2 evaluated literally, vortex by vortex: the definition the
    /// fast [`VortexField`] is tested against.
    pub fn velocity_direct(&self, p: [f64; 2]) -> [f64; 2] {
        let [mut u, mut v] = self.background_mps;
        for k in &self.vortices {
            let dx = p[0] - k.center[0];
            let dy = p[1] - k.center[1];
            let r2 = dx * dx + dy * dy;
            if r2 < R2_EPS {
                continue;
            }
            let f = k.strength / (2.0 * std::f64::consts::PI * r2)
                * (1.0 - (-r2 / (k.radius * k.radius)).exp());
            u += -f * dy;
            v += f * dx;
        }
        [u, v]
    }

    /// Largest speed of this field bound from above by the sum of each vortex's peak speed
    /// plus the background (useful as an admissible bound for heuristics).
    pub fn speed_bound_mps(&self) -> f64 {
        // A Lamb vortex peaks at r^2 ~= 1.2564 zeta^2 with speed ~= 0.6382 eta / (2 pi zeta).
        let peak: f64 = self
            .vortices
            .iter()
            .map(|k| 0.6382 * k.strength.abs() / (2.0 * std::f64::consts::PI * k.radius))
            .sum();
        self.background_mps[0].hypot(self.background_mps[1]) + peak * 1.001
    }
}

/// Vortices and background plus a grid: what a scenario with `[current.grid]` evaluates.
pub struct GriddedField {
    vortices: VortexField,
    grid: Arc<Grid>,
    /// Taken once: every evaluated path asks.
    has_land: bool,
    speed_bound: f64,
}

impl CurrentField for GriddedField {
    fn is_steady(&self) -> bool {
        self.grid.is_steady()
    }

    fn held_after_s(&self) -> f64 {
        // The vortices are steady; the grid holds its last frame after it (`Grid::bracket`).
        match self.grid.times_s.last() {
            Some(&t) if !self.grid.is_steady() => t,
            _ => f64::NEG_INFINITY,
        }
    }

    fn speed_bound_mps(&self) -> f64 {
        self.speed_bound
    }

    fn is_land(&self, p: [f64; 2]) -> bool {
        self.grid.is_land(p)
    }

    fn has_land(&self) -> bool {
        self.has_land
    }

    fn land_margin(&self, p: [f64; 2]) -> f64 {
        self.grid.land_margin(p)
    }

    fn velocities_at_times(
        &self,
        times: &[f64],
        xs: &[f64],
        ys: &[f64],
        u: &mut [f64],
        v: &mut [f64],
    ) {
        let n = xs.len();
        let cells: Vec<_> = (0..n)
            .map(|i| self.grid.locate_point([xs[i], ys[i]]))
            .collect();
        for (k, &t) in times.iter().enumerate() {
            let (u, v) = (&mut u[k * n..(k + 1) * n], &mut v[k * n..(k + 1) * n]);
            self.vortices.velocities(t, xs, ys, u, v);
            for i in 0..n {
                let g = cells[i].and_then(|c| self.grid.sample_in(t, c));
                [u[i], v[i]] = plus_grid([u[i], v[i]], g);
            }
        }
    }

    fn velocity_then(
        &self,
        t: f64,
        p: [f64; 2],
        next: &mut dyn FnMut([f64; 2]) -> Option<f64>,
    ) -> ([f64; 2], Option<[f64; 2]>) {
        // The vortices are steady: their part is the same at both times.
        let w = self.vortices.velocity(t, p);
        let cell = self.grid.locate_point(p);
        let at = |t: f64| plus_grid(w, cell.and_then(|c| self.grid.sample_in(t, c)));
        let first = at(t);
        let second = next(first).map(at);
        (first, second)
    }

    fn velocities(&self, t_s: f64, xs: &[f64], ys: &[f64], u: &mut [f64], v: &mut [f64]) {
        self.vortices.velocities(t_s, xs, ys, u, v);
        for i in 0..xs.len() {
            let g = self.grid.sample(t_s, [xs[i], ys[i]]);
            [u[i], v[i]] = plus_grid([u[i], v[i]], g);
        }
    }
}

/// The vortices' current `w` plus the grid's `g` at a point, or NaN where the grid has none
/// (land, MODEL.md §15).
#[inline]
fn plus_grid(w: [f64; 2], g: Option<[f64; 2]>) -> [f64; 2] {
    match g {
        Some(c) => [w[0] + c[0], w[1] + c[1]],
        None => [f64::NAN, f64::NAN],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn one(cx: f64, cy: f64, eta: f64, zeta: f64) -> CurrentSource {
        CurrentSource {
            levels: None,
            members: None,
            member_levels: None,
            background_mps: [0.0, 0.0],
            vortices: vec![Vortex {
                center: [cx, cy],
                strength: eta,
                radius: zeta,
            }],
            grid: None,
        }
    }

    #[test]
    fn single_vortex_against_hand_computation() {
        // Vortex at (10, 20), eta = 15, zeta = 2; point (13, 24): dx = 3, dy = 4, r2 = 25.
        // f = 15 / (2 pi 25) (1 - e^{-25/4}) = 0.0954929658551372 * (1 - 0.0019304541362277)
        //   = 0.095308621064...; u = -4 f = -0.381234484256886, v = 3 f = 0.285925863192665
        let c = one(10.0, 20.0, 15.0, 2.0);
        let f = 15.0 / (2.0 * PI * 25.0) * (1.0 - 0.001_930_454_136_227_7);
        let want = [-4.0 * f, 3.0 * f];
        assert!((want[0] - -0.381_234_484_256_886).abs() < 1e-12, "{want:?}");
        let got = c.velocity_direct([13.0, 24.0]);
        assert!((got[0] - want[0]).abs() < 1e-14 && (got[1] - want[1]).abs() < 1e-14);
        let fast = VortexField::new(&c).velocity(0.0, [13.0, 24.0]);
        assert!((fast[0] - want[0]).abs() < 1e-14 && (fast[1] - want[1]).abs() < 1e-14);
    }

    #[test]
    fn flow_is_counterclockwise_for_positive_strength_and_zero_at_centre() {
        let c = one(50.0, 50.0, 15.0, 2.0);
        // East of the centre the flow goes north.
        let e = c.velocity_direct([51.0, 50.0]);
        assert!(e[0].abs() < 1e-15 && e[1] > 0.0);
        assert_eq!(c.velocity_direct([50.0, 50.0]), [0.0, 0.0]);
        assert_eq!(VortexField::new(&c).velocity(0.0, [50.0, 50.0]), [0.0, 0.0]);
    }

    #[test]
    fn background_adds_uniformly() {
        let mut c = one(0.0, 0.0, 0.0, 1.0);
        c.background_mps = [0.3, -0.7];
        assert_eq!(VortexField::new(&c).velocity(0.0, [5.0, 5.0]), [0.3, -0.7]);
    }

    #[test]
    fn fast_field_matches_the_literal_formula() {
        // Many vortices, points both near and far, across several blocks.
        let mut c = CurrentSource::default();
        for k in 0..50 {
            let t = k as f64;
            c.vortices.push(Vortex {
                center: [(t * 37.3) % 100.0, (t * 61.7) % 100.0],
                strength: 15.0 - t * 0.4,
                radius: 1.0 + (k % 3) as f64,
            });
        }
        let n = 1000;
        let xs: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let ys: Vec<f64> = (0..n).map(|i| 100.0 - i as f64 * 0.093).collect();
        let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
        VortexField::new(&c).velocities(0.0, &xs, &ys, &mut u, &mut v);
        for i in 0..n {
            let want = c.velocity_direct([xs[i], ys[i]]);
            let scale = want[0].hypot(want[1]).max(1e-3);
            assert!((u[i] - want[0]).abs() < 1e-13 * scale, "u at {i}");
            assert!((v[i] - want[1]).abs() < 1e-13 * scale, "v at {i}");
        }
    }

    #[test]
    fn exp_cutoff_is_below_half_an_ulp_of_one() {
        assert!((-EXP_CUTOFF).exp() < f64::EPSILON / 2.0);
        assert_eq!(1.0 - (-EXP_CUTOFF).exp(), 1.0);
    }

    #[test]
    fn speed_bound_holds() {
        let c = one(0.0, 0.0, 15.0, 2.0);
        let peak = (1..4000)
            .map(|i| {
                let v = c.velocity_direct([i as f64 * 0.002, 0.0]);
                v[0].hypot(v[1])
            })
            .fold(0.0, f64::max);
        assert!(peak <= c.speed_bound_mps() && peak > 0.99 * c.speed_bound_mps());
        assert_eq!(c.field().speed_bound_mps(), c.speed_bound_mps());
        assert!(c.is_steady() && c.field().is_steady());
    }
}
