//! Continuous refinement of a path: a local optimizer over the control points of a path
//! family, costed with the evaluator's own stages (MODEL.md §3–5 in f64).
//!
//! A family is a spline table: degree 1 for a polyline of waypoints (a clamped uniform
//! degree-1 B-spline passes through its control points, joined by straight legs), or the
//! scenario's own degree-`k` family. The objective is the travel time plus a quadratic
//! penalty for path points inside a thin band around each obstacle disc (tested at the
//! point's arrival time) and outside the domain; in the hard stages any point closer than
//! [`MARGIN_CELLS`] to a disc, or outside the domain, makes the path infeasible. The band
//! shrinks stage by stage so the result can touch an obstacle up to that margin.
//!
//! The optimizer is L-BFGS with a backtracking line search whose trial steps are costed as
//! one parallel batch. Gradients are finite differences: for a spline, forward differences
//! of whole paths (one batch of `2m` paths); for a polyline, central differences costed on
//! the two legs a waypoint moves ([`Objective::polyline`]), which is what makes 256-leg
//! polylines affordable.

use std::ops::ControlFlow;

use rayon::prelude::*;

use crate::evaluation::context::{Context, Scratch, ScratchPool};
use crate::evaluation::cpu::{Pieces, sample_path, sample_path_scaled, time_path, walk};
use crate::planning::lbfgs::{direction, dot};

/// The clearance (cells) the refined paths keep from every obstacle disc: MODEL.md §12's
/// near-boundary threshold, so every backend agrees that the path is clear.
pub const MARGIN_CELLS: f64 = 1e-3;

/// Penalty weight, s per cell² per path point: stiff enough that a point settles within a
/// few micro-cells of the band's edge, where the travel time's pull balances it.
const WEIGHT: f64 = 1e5;

/// Finite-difference step, cells (1 cm at 1 km cells).
const FD_STEP: f64 = 1e-5;

/// L-BFGS memory.
const MEMORY: usize = 8;

/// Step lengths tried per line search, halving from the first.
const LINE_STEPS: usize = 10;

/// In 3-D, where the pitch limit and the floor are walls a step often crosses.
const LINE_STEPS_3D: usize = 20;

/// The metres in one unit of a refined path's depth (MODEL.md §19): the domain's depth
/// over a quarter of its longer side in cells (20 m on deep-route's 500 m and 100 cells),
/// so that a step, a difference and a penalty band move a path comparably along all three
/// axes. Tried on deep-route and the z-level fixtures: a unit of a quarter, a half, two
/// and four times this refined 0.1-0.2 % worse, or left the fitted spline infeasible.
pub fn depth_unit_m(domain: &crate::model::scenario::Domain, depth_m: f64) -> f64 {
    4.0 * depth_m / domain.width.max(domain.height)
}

/// One stage of the objective.
#[derive(Debug, Clone, Copy)]
pub struct Stage {
    /// Width of the penalty band around each disc, cells.
    pub band: f64,
    /// Hard stage: points within [`MARGIN_CELLS`] of a disc, or outside the domain, make
    /// the path infeasible. A soft stage penalises them instead, to pull an infeasible start
    /// out of the obstacles.
    pub hard: bool,
}

/// The travel time plus penalties of paths of one family.
pub struct Objective<'a> {
    ctx: &'a Context,
    scratch: ScratchPool,
    /// For a polyline family, the samples per leg: a waypoint then moves only the points of
    /// its two legs, so its gradient is costed on those alone.
    per_leg: Option<usize>,
    /// Whether some obstacle moves or grows: then a change of time upstream moves the
    /// penalty of every later point.
    dynamic: bool,
    /// The fastest a moving disc's edge moves, cells/s (`|v| + growth`).
    max_rate: f64,
    /// In 3-D, the metres in one unit of a control point's depth ([`depth_unit_m`]).
    z_unit: f64,
}

/// Which obstacles a penalty covers.
#[derive(Clone, Copy, PartialEq)]
enum Discs {
    All,
    Moving,
}

impl<'a> Objective<'a> {
    pub fn new(ctx: &'a Context) -> Objective<'a> {
        Objective {
            ctx,
            scratch: ScratchPool::new(ctx),
            per_leg: None,
            dynamic: ctx.discs.iter().any(|d| d.is_dynamic()),
            max_rate: ctx.discs.iter().map(|d| d.edge_speed()).fold(0.0, f64::max),
            z_unit: ctx
                .depth
                .map_or(1.0, |d| depth_unit_m(&ctx.domain, d.depth_m)),
        }
    }

    /// The objective of a degree-1 family whose legs have `per_leg` samples each (every
    /// waypoint a sample point), with the cheap local gradient.
    pub fn polyline(ctx: &'a Context, per_leg: usize) -> Objective<'a> {
        assert_eq!(ctx.table.degree, 1);
        assert_eq!(ctx.dims(), 2, "the local gradient is the plane's");
        assert_eq!(ctx.table.samples(), (ctx.m + 1) * per_leg + 1);
        Objective {
            per_leg: Some(per_leg),
            ..Objective::new(ctx)
        }
    }

    /// The penalty of one path point at depth `z` (m; 0 in 2-D) and time `t` (`+inf` where
    /// a hard stage forbids it). In 3-D an obstacle's depth range counts, the distance to
    /// it in depth units.
    fn point_penalty(&self, stage: Stage, p: [f64; 2], z: f64, t: f64, which: Discs) -> f64 {
        let mut pen = 0.0;
        if which == Discs::All {
            let d = &self.ctx.domain;
            // In 3-D a path's depths stay in the domain: its control points' are clamped.
            let out = (-p[0]).max(p[0] - d.width).max(-p[1]).max(p[1] - d.height);
            if out > 0.0 {
                if stage.hard {
                    return f64::INFINITY;
                }
                pen += (out + stage.band) * (out + stage.band);
            }
        }
        for o in &self.ctx.discs {
            if which == Discs::Moving && !o.is_dynamic() {
                continue;
            }
            let (c, r) = o.at(t);
            let mut gap = (p[0] - c[0]).hypot(p[1] - c[1]) - r;
            if let (Some([top, bottom]), Some(dp)) = (o.depth_m, self.ctx.depth) {
                // The signed distance to the cylinder between its depths; a top at the
                // surface or a bottom at the floor is no way out.
                let above = if top > 0.0 {
                    top - z
                } else {
                    f64::NEG_INFINITY
                };
                let below = if bottom < dp.depth_m {
                    z - bottom
                } else {
                    f64::NEG_INFINITY
                };
                let v = above.max(below) / self.z_unit;
                gap = if v > 0.0 && gap > 0.0 {
                    gap.hypot(v)
                } else {
                    gap.max(v)
                };
            }
            if gap < stage.band {
                if stage.hard && gap < MARGIN_CELLS {
                    return f64::INFINITY;
                }
                pen += (stage.band - gap) * (stage.band - gap);
            }
        }
        pen
    }

    pub fn context(&self) -> &Context {
        self.ctx
    }

    /// The objective of one path (control points in cells): travel time in seconds plus the
    /// stage's penalty, `+inf` where it is infeasible. A 3-D path (MODEL.md §19) has its
    /// depths in depth units, clamped to the domain's (the spline's points are convex
    /// combinations of its control points, so they stay in it: paths run along the surface
    /// and the floor, and a penalty there would break the differences), and its pitch limit
    /// is a wall with a band before it (`add_pitch_penalty`); land and a current too strong
    /// are walls.
    pub fn value(&self, stage: Stage, x: &[f64], s: &mut Scratch) -> f64 {
        let ctx = self.ctx;
        let three_d = ctx.depth.is_some();
        if three_d {
            sample_path_scaled(ctx, x, self.z_unit, true, s);
        } else {
            sample_path(ctx, x, s);
        }
        // Too steep is the pitch band's to say below, penalised in a soft stage.
        let Some((t, _)) = time_path(ctx, s) else {
            return f64::INFINITY;
        };
        let mut pen = 0.0;
        for i in 0..s.xs.len() {
            let z = if three_d { s.zs[i] } else { 0.0 };
            pen += self.point_penalty(stage, [s.xs[i], s.ys[i]], z, s.tau[i], Discs::All);
            if pen == f64::INFINITY {
                return pen;
            }
        }
        if three_d && !self.add_pitch_penalty(stage, s, &mut pen) {
            return f64::INFINITY;
        }
        t + WEIGHT * pen
    }

    /// Adds to `pen`, segment by segment, a 3-D path's pitch penalty: the pitch's distance
    /// from the limit as a fraction of it (1 level, 0 at the limit), free of units, as a
    /// segment's length is not; its band at most a twentieth, since the paths that gain by
    /// diving dive at the limit. False where a hard stage meets the wall.
    fn add_pitch_penalty(&self, stage: Stage, s: &Scratch, pen: &mut f64) -> bool {
        let ctx = self.ctx;
        let (cell, tan) = (
            ctx.domain.cell_size_m,
            ctx.depth.map_or(1.0, |d| d.tan_pitch()),
        );
        let band = stage.band.min(0.05);
        for i in 0..s.xs.len() - 1 {
            let reach = (s.xs[i + 1] - s.xs[i]).hypot(s.ys[i + 1] - s.ys[i]) * cell * tan;
            let dz = (s.zs[i + 1] - s.zs[i]).abs();
            let gap = if reach > 0.0 {
                1.0 - dz / reach
            } else if dz > 0.0 {
                -1.0
            } else {
                1.0
            };
            if gap < band {
                if stage.hard && gap < MARGIN_CELLS {
                    return false;
                }
                *pen += (band - gap) * (band - gap);
            }
        }
        true
    }

    /// The objective of each path in `xs` (paths after one another), in parallel.
    pub fn values(&self, stage: Stage, xs: &[f64], out: &mut [f64]) {
        let n = self.ctx.dims() * self.ctx.m;
        out.par_iter_mut().zip(xs.par_chunks(n)).for_each(|(o, x)| {
            let mut s = self.scratch.get();
            *o = self.value(stage, x, &mut s);
        });
    }

    fn one(&self, stage: Stage, x: &[f64]) -> f64 {
        let mut out = [0.0];
        self.values(stage, x, &mut out);
        out[0]
    }

    /// The gradient at `x` (whose objective is `fx`).
    fn gradient(&self, stage: Stage, x: &[f64], fx: f64, g: &mut [f64], buf: &mut Vec<f64>) {
        match self.per_leg {
            Some(k) => self.local_gradient(stage, x, k, g),
            None => self.batch_gradient(stage, x, fx, g, buf),
        }
    }

    /// Central differences for a polyline, each costed on the two legs a waypoint moves
    /// (and, with moving obstacles, the later points whose times shift).
    fn local_gradient(&self, stage: Stage, x: &[f64], k: usize, g: &mut [f64]) {
        let ctx = self.ctx;
        // The calling thread's scratch holds the base path; the workers below only read it.
        let mut guard = self.scratch.get();
        let s = &mut *guard;
        sample_path(ctx, x, s);
        if time_path(ctx, s).is_none() {
            g.fill(0.0);
            return;
        }
        let pts = s.xs.len();
        let pen: Vec<f64> = (0..pts)
            .map(|i| self.point_penalty(stage, [s.xs[i], s.ys[i]], 0.0, s.tau[i], Discs::All))
            .collect();
        let pen_moving: Vec<f64> = if self.dynamic {
            (0..pts)
                .map(|i| {
                    self.point_penalty(stage, [s.xs[i], s.ys[i]], 0.0, s.tau[i], Discs::Moving)
                })
                .collect()
        } else {
            Vec::new()
        };
        // Points further than a cell beyond the band from every moving disc keep a zero
        // penalty under any time shift that moves a disc by less than a cell.
        let near_moving: Vec<usize> = (0..pts)
            .filter(|&i| {
                self.ctx.discs.iter().filter(|d| d.is_dynamic()).any(|d| {
                    let (c, r) = d.at(s.tau[i]);
                    (s.xs[i] - c[0]).hypot(s.ys[i] - c[1]) - r < stage.band + 1.0
                })
            })
            .collect();
        let base = LocalBase {
            s,
            pen: &pen,
            pen_moving: &pen_moving,
            near_moving: &near_moving,
            k,
        };
        g.par_iter_mut().enumerate().for_each_init(
            || LocalBuf::new(2 * k),
            |buf, (i, gi)| {
                let (j, axis) = (i / 2 + 1, i % 2);
                let up = self.local_delta(stage, &base, j, axis, FD_STEP, buf);
                let down = self.local_delta(stage, &base, j, axis, -FD_STEP, buf);
                *gi = match (up.is_finite(), down.is_finite()) {
                    (true, true) => (up - down) / (2.0 * FD_STEP),
                    (true, false) => up / FD_STEP,
                    (false, true) => -down / FD_STEP,
                    (false, false) => 0.0,
                };
            },
        );
    }

    /// The change of the objective when waypoint `j` (polygon index) moves by `h` cells
    /// along `axis`.
    fn local_delta(
        &self,
        stage: Stage,
        b: &LocalBase,
        j: usize,
        axis: usize,
        h: f64,
        buf: &mut LocalBuf,
    ) -> f64 {
        let ctx = self.ctx;
        let s = b.s;
        let k = b.k;
        let (lo, hi) = ((j - 1) * k, (j + 1) * k);
        // Points lo and hi (the neighbouring waypoints) stay; those between move by their
        // basis weight times h.
        for (r, i) in (lo..=hi).enumerate() {
            let w = if i <= j * k {
                (i - lo) as f64 / k as f64
            } else {
                (hi - i) as f64 / k as f64
            };
            buf.px[r] = s.xs[i] + if axis == 0 { h * w } else { 0.0 };
            buf.py[r] = s.ys[i] + if axis == 1 { h * w } else { 0.0 };
        }
        let n = hi - lo;
        for r in 0..n {
            buf.mx[r] = 0.5 * (buf.px[r] + buf.px[r + 1]);
            buf.my[r] = 0.5 * (buf.py[r] + buf.py[r + 1]);
        }
        // The points after `hi` keep their timing up to the shift, a first-order view there;
        // the objective itself is exact.
        let mut dpen = 0.0;
        let pieces = Pieces::first(n, &buf.mx, &buf.my, &mut buf.cu, &mut buf.cv);
        let (px, py) = (&buf.px, &buf.py);
        let delta = |r: usize| ([px[r + 1] - px[r], py[r + 1] - py[r]], 0.0);
        let walked = walk(ctx, pieces, 0.0, s.tau[lo], delta, |r, t, dt| {
            if r + 1 < n {
                let i = lo + r + 1;
                let p = [px[r + 1], py[r + 1]];
                dpen += self.point_penalty(stage, p, 0.0, t + dt, Discs::All) - b.pen[i];
            }
            ControlFlow::Continue(())
        });
        let Ok(t) = walked else {
            return f64::INFINITY;
        };
        let shift = t - s.tau[hi];
        if self.dynamic && shift != 0.0 {
            let mut later = |i: usize| {
                let p = [s.xs[i], s.ys[i]];
                dpen += self.point_penalty(stage, p, 0.0, s.tau[i] + shift, Discs::Moving)
                    - b.pen_moving[i];
            };
            if shift.abs() * self.max_rate < 1.0 {
                let from = b.near_moving.partition_point(|&i| i < hi);
                b.near_moving[from..].iter().for_each(|&i| later(i));
            } else {
                (hi..s.xs.len()).for_each(later);
            }
        }
        if !dpen.is_finite() {
            return f64::INFINITY;
        }
        shift + WEIGHT * dpen
    }

    /// Forward differences (backward where a forward step is infeasible), one batch.
    fn batch_gradient(&self, stage: Stage, x: &[f64], fx: f64, g: &mut [f64], buf: &mut Vec<f64>) {
        let n = x.len();
        for dir in [1.0, -1.0] {
            let todo: Vec<usize> = if dir > 0.0 {
                (0..n).collect()
            } else {
                (0..n).filter(|&i| !g[i].is_finite()).collect()
            };
            if todo.is_empty() {
                break;
            }
            buf.clear();
            for &i in &todo {
                let at = buf.len() + i;
                buf.extend_from_slice(x);
                buf[at] += dir * FD_STEP;
            }
            let mut f = vec![0.0; todo.len()];
            self.values(stage, buf, &mut f);
            for (&i, &fi) in todo.iter().zip(&f) {
                g[i] = if fi.is_finite() {
                    dir * (fi - fx) / FD_STEP
                } else if dir > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
            }
        }
    }

    /// Minimises the stage's objective from `x` with L-BFGS, at most `iterations` steps;
    /// returns the final value (`x` is left at the best point found).
    pub fn minimize(&self, stage: Stage, x: &mut [f64], iterations: usize) -> f64 {
        self.minimize_until(stage, x, iterations, None)
    }

    /// [`Objective::minimize`], stopping early once `x` is feasible for `goal` (a soft
    /// stage that only has to pull a path out of the obstacles).
    fn minimize_until(
        &self,
        stage: Stage,
        x: &mut [f64],
        iterations: usize,
        goal: Option<Stage>,
    ) -> f64 {
        let n = x.len();
        let mut fx = self.one(stage, x);
        if !fx.is_finite() {
            return fx;
        }
        let mut g = vec![0.0; n];
        let mut buf = Vec::new();
        self.gradient(stage, x, fx, &mut g, &mut buf);
        let mut mem: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        let steps = if self.ctx.depth.is_some() {
            LINE_STEPS_3D
        } else {
            LINE_STEPS
        };
        let mut trial = vec![0.0; n * steps];
        let mut ft = vec![0.0; steps];
        let mut stalls = 0;
        for _ in 0..iterations {
            let mut d = direction(&g, &mem);
            let mut gd = dot(&g, &d);
            if gd.is_nan() || gd >= 0.0 {
                mem.clear();
                d = g.iter().map(|v| -v).collect();
                gd = -dot(&g, &g);
            }
            if gd == 0.0 {
                break;
            }
            // The first step moves no point further than a tenth of a cell before L-BFGS
            // has curvature to scale it.
            let dmax = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let alpha0 = if mem.is_empty() { 0.1 / dmax } else { 1.0 };
            // Longest steps first, as many at once as there are threads (at least two), the
            // rest only when none of those is accepted.
            let first = rayon::current_num_threads().clamp(2, steps);
            let mut accepted = None;
            for (from, to) in [(0, first), (first, steps)] {
                for j in from..to {
                    let a = alpha0 * 0.5f64.powi(j as i32);
                    let row = &mut trial[j * n..(j + 1) * n];
                    for i in 0..n {
                        row[i] = x[i] + a * d[i];
                    }
                }
                self.values(stage, &trial[from * n..to * n], &mut ft[from..to]);
                accepted = (from..to).find(|&j| {
                    let a = alpha0 * 0.5f64.powi(j as i32);
                    ft[j] <= fx + 1e-4 * a * gd
                });
                if accepted.is_some() {
                    break;
                }
            }
            let Some(j) = accepted else {
                if mem.is_empty() {
                    break;
                }
                mem.clear();
                continue;
            };
            let f_new = ft[j];
            let x_new = trial[j * n..(j + 1) * n].to_vec();
            let mut g_new = vec![0.0; n];
            self.gradient(stage, &x_new, f_new, &mut g_new, &mut buf);
            let s: Vec<f64> = x_new.iter().zip(x.iter()).map(|(a, b)| a - b).collect();
            let y: Vec<f64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
            if dot(&s, &y) > 1e-12 && y.iter().all(|v| v.is_finite()) {
                if mem.len() == MEMORY {
                    mem.remove(0);
                }
                mem.push((s, y));
            }
            stalls = if fx - f_new < 1e-10 * fx.abs() {
                stalls + 1
            } else {
                0
            };
            x.copy_from_slice(&x_new);
            fx = f_new;
            g = g_new;
            if stalls >= 3 || goal.is_some_and(|h| self.one(h, x).is_finite()) {
                break;
            }
        }
        fx
    }

    /// Runs the stages in order from `x`, with a soft pass first when `x` is infeasible for
    /// a hard stage; with `early_exit` that pass ends at the first clear path, else it runs
    /// to convergence (the two can end in different local optima). Returns the objective
    /// of the last stage.
    pub fn polish(
        &self,
        stages: &[Stage],
        x: &mut [f64],
        iterations: usize,
        early_exit: bool,
    ) -> f64 {
        let mut f = f64::INFINITY;
        for &st in stages {
            if st.hard && !self.one(st, x).is_finite() {
                let soft = Stage {
                    band: st.band.max(4.0 * MARGIN_CELLS),
                    hard: false,
                };
                let goal = early_exit.then_some(st);
                self.minimize_until(soft, x, iterations, goal);
            }
            f = self.minimize(st, x, iterations);
        }
        f
    }
}

/// The path a local gradient perturbs: its points, times and per-point penalties.
struct LocalBase<'s> {
    s: &'s Scratch,
    pen: &'s [f64],
    pen_moving: &'s [f64],
    /// Points within a cell of the band of some moving disc, ascending.
    near_moving: &'s [usize],
    k: usize,
}

/// The moved points of two legs and their segments' midpoints and currents.
struct LocalBuf {
    px: Vec<f64>,
    py: Vec<f64>,
    mx: Vec<f64>,
    my: Vec<f64>,
    cu: Vec<f64>,
    cv: Vec<f64>,
}

impl LocalBuf {
    fn new(segments: usize) -> LocalBuf {
        let z = |n| vec![0.0; n];
        LocalBuf {
            px: z(segments + 1),
            py: z(segments + 1),
            mx: z(segments),
            my: z(segments),
            cu: z(segments),
            cv: z(segments),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::graph::fit::resample;

    #[test]
    fn the_local_polyline_gradient_matches_whole_path_differences() {
        // Vortices, a fixed and a moving obstacle near the path, points inside the band.
        let mut s = crate::testkit::open_scenario(12);
        s.current.vortices = vec![
            crate::testkit::vortex([20.0, 30.0], 15.0, 2.0),
            crate::testkit::vortex([45.0, 55.0], -10.0, 3.0),
        ];
        s.obstacles = vec![
            crate::testkit::obstacle([30.0, 42.0], 1.0, 0.0, [0.0, 0.0]),
            crate::testkit::obstacle([40.0, 50.0], 1.0, 0.05, [0.3, -0.2]),
        ];
        let legs = 8;
        let per_leg = 6;
        let mut ctx = Context::new(&s);
        ctx.table = crate::model::spline::SplineTable::new(
            legs + 1,
            1,
            crate::model::spline::sample_parameters(legs * per_leg - 1),
        );
        ctx.m = legs - 1;
        let mut x = resample(&[s.start, s.goal], legs);
        for (i, v) in x.iter_mut().enumerate() {
            *v += 0.7 * ((i * 7 % 5) as f64 - 2.0);
        }
        let local = Objective::polyline(&ctx, per_leg);
        let whole = Objective::new(&ctx);
        let stage = Stage {
            band: 3.0,
            hard: false,
        };
        let fx = whole.one(stage, &x);
        assert!(
            fx.is_finite() && fx > s.straight_distance_m() / 5.0 + 1.0,
            "{fx}"
        );
        let (mut gl, mut gw) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        local.gradient(stage, &x, fx, &mut gl, &mut Vec::new());
        // Whole-path central differences with a larger step for the reference.
        for i in 0..x.len() {
            let (mut a, mut b) = (x.clone(), x.clone());
            a[i] += 1e-4;
            b[i] -= 1e-4;
            gw[i] = (whole.one(stage, &a) - whole.one(stage, &b)) / 2e-4;
        }
        for i in 0..x.len() {
            let scale = gw[i].abs().max(1.0);
            assert!(
                (gl[i] - gw[i]).abs() < 1e-3 * scale,
                "{i}: {} vs {}",
                gl[i],
                gw[i]
            );
        }
        assert!(
            gw.iter().any(|g| g.abs() > 1e3),
            "the penalty must be active: {gw:?}"
        );
    }

    #[test]
    fn lbfgs_straightens_a_bent_path_in_still_water() {
        // Zero current: the optimum of any family is the straight line, time l / V.
        let s = crate::testkit::open_scenario(4);
        let ctx = Context::new(&s);
        let obj = Objective::new(&ctx);
        let mut x = vec![20.0, 10.0, 30.0, 40.0, 35.0, 45.0, 50.0, 60.0];
        let st = Stage {
            band: 0.01,
            hard: true,
        };
        let f = obj.polish(&[st], &mut x, 300, true);
        let straight = s.straight_distance_m() / s.speed_mps;
        assert!(
            f >= straight - 1e-6 && f < straight * (1.0 + 1e-7),
            "{f} vs {straight}"
        );
    }
}
