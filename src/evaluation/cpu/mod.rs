//! The reference evaluator: MODEL.md §3–6 in f64, one path per task, spread over all cores.
//!
//! A path goes through the stages of `shaders/evaluate.wgsl`, each a function here under the
//! shader's name for it, so the two read side by side and a parity test can compare them
//! stage by stage:
//!
//! | stage | MODEL.md | CPU (here) | WGSL |
//! |---|---|---|---|
//! | spline points `K_i` | §3 | [`sample_path`] | `spline_point` |
//! | current at each segment midpoint | §2 | [`segment_currents`] | `current_at` |
//! | ground-velocity solve, `t_i` | §4 | [`segment_times`] ([`piece_time`]) | `segment_time` |
//! | arrival times `tau_i` | §4 | [`arrival_times`] | the tile scan in `evaluate` |
//! | domain and obstacles at `tau_i` | §5–6 | [`check_path`] | `check_point` |
//!
//! [`time_path`] runs the middle three (`timing`). A steady 2-D field takes every
//! midpoint's current in one batch before the times, as the shader takes its segments in
//! parallel; a time-varying field needs `tau_{i-1}` for segment `i`'s current (MODEL.md
//! §15), so [`time_path`] then walks the segments in order ([`walk`]), as it does a path
//! with depth. Every stage is one function for the plane and for depth; what differs, the
//! margins, is the [`Dimension`]'s. Scratch buffers live in the evaluator, one set per
//! worker thread, so the hot loop allocates nothing.

use rayon::prelude::*;

use crate::evaluation::{
    EvalError, Evaluation, Evaluator, Failure, check_buffer, check_rebind, within_limits,
};
pub mod depth;
#[cfg(test)]
mod gridded_tests;
pub mod members;
mod timing;

pub use timing::{
    Pieces, PolylineBuf, arrival_times, piece_time, segment_currents, segment_times, time_path,
    walk, walk_polyline,
};

use crate::evaluation::context::{Context, Scratch, ScratchPool};
use crate::model::scenario::{MovingDisc, Scenario};

/// Ground speeds at or below this (m/s) make no headway (MODEL.md §4).
pub const MIN_GROUND_SPEED: f64 = 1e-9;

/// Paths handed to a worker at a time: small enough to balance 200 paths over many cores,
/// large enough that scheduling costs nothing next to ~60k vortex terms per path.
const PATHS_PER_TASK: usize = 4;

/// Stage 1: the control polygon `[S, p_1..p_m, D]` and its spline points, in a 3-D
/// scenario with their depths (MODEL.md §19).
pub fn sample_path(ctx: &Context, cps: &[f64], s: &mut Scratch) {
    sample_path_scaled(ctx, cps, 1.0, false, s)
}

/// [`sample_path`] with a 3-D path's control-point depths in units of `z_unit` metres (the
/// baseline's refinement scales them to move alike along all three axes), and, with
/// `clamp`, held to the domain's depths ([`depth::clamp_depth`]); a 2-D path ignores both.
pub fn sample_path_scaled(ctx: &Context, cps: &[f64], z_unit: f64, clamp: bool, s: &mut Scratch) {
    let (m, dims) = (ctx.m, ctx.dims());
    s.px[0] = ctx.start[0];
    s.py[0] = ctx.start[1];
    for j in 0..m {
        s.px[j + 1] = cps[dims * j];
        s.py[j + 1] = cps[dims * j + 1];
    }
    s.px[m + 1] = ctx.goal[0];
    s.py[m + 1] = ctx.goal[1];
    ctx.table.sample(&s.px, &s.py, &mut s.xs, &mut s.ys);
    if let Some(d) = ctx.depth {
        s.pz[0] = d.start_m;
        for j in 0..m {
            let z = cps[dims * j + 2] * z_unit;
            s.pz[j + 1] = if clamp {
                depth::clamp_depth(z, d.depth_m)
            } else {
                z
            };
        }
        s.pz[m + 1] = d.goal_m;
        ctx.table.sample_axis(&s.pz, &mut s.zs);
    }
    if let Some(table) = &ctx.speeds {
        // MODEL.md §21: the spline of `[v_1, v_1, .., v_m, v_m]` at each segment's midpoint.
        for j in 0..m {
            s.pv[j + 1] = cps[dims * j + dims - 1];
        }
        s.pv[0] = s.pv[1];
        s.pv[m + 1] = s.pv[m];
        table.values(&s.pv, &mut s.vs);
    }
}

/// Segment `i`'s length (cells), the current along it (`c_par`, m/s) and `V^2 - c_perp^2`
/// (MODEL.md §4), or `None` for a zero-length segment, which takes no time.
fn headway(s: &Scratch, i: usize, v2: f64) -> Option<(f64, f64, f64)> {
    let dx = s.xs[i + 1] - s.xs[i];
    let dy = s.ys[i + 1] - s.ys[i];
    let len = (dx * dx + dy * dy).sqrt();
    if len <= 0.0 {
        return None;
    }
    let (ux, uy) = (dx / len, dy / len);
    let c_par = s.cu[i] * ux + s.cv[i] * uy;
    let c_perp = s.cu[i] * uy - s.cv[i] * ux;
    Some((len, c_par, v2 - c_perp * c_perp))
}

/// Whether some segment's midpoint is over land (MODEL.md §15): the first reason of all, and
/// one that does not depend on time, so every segment is tested. `timed` is whether
/// [`time_path`] reached the end: then (and always for a steady field) every segment's
/// current is in `s.cu`, NaN over land, and no lookup is repeated. In 3-D the land is the
/// z-level grid's at each midpoint's depth.
pub fn crosses_land(ctx: &Context, s: &Scratch, timed: bool) -> bool {
    if ctx.depth.is_some() {
        // In 3-D (MODEL.md §19) a z-level grid's land at each midpoint's depth: a land
        // corner at a bracketing level, or below the deepest level.
        let Some(l) = ctx.levels.as_deref() else {
            return false;
        };
        return (0..s.xs.len() - 1).any(|i| {
            let mid = [0.5 * (s.xs[i] + s.xs[i + 1]), 0.5 * (s.ys[i] + s.ys[i + 1])];
            l.is_land(mid, 0.5 * (s.zs[i] + s.zs[i + 1]))
        });
    }
    if !ctx.field.has_land() {
        return false;
    }
    if timed || ctx.field.is_steady() {
        return s.cu.iter().any(|c| c.is_nan());
    }
    (0..s.xs.len() - 1).any(|i| {
        let mid = [0.5 * (s.xs[i] + s.xs[i + 1]), 0.5 * (s.ys[i] + s.ys[i + 1])];
        ctx.field.is_land(mid)
    })
}

/// Stage 3: the first failure among the path points, domain before obstacles (§14 order).
/// Land, the first reason of all, is [`crosses_land`]'s.
pub fn check_path(ctx: &Context, s: &Scratch) -> Option<Failure> {
    let d = &ctx.domain;
    // In 3-D the box has a floor and an obstacle a depth range (MODEL.md §19).
    let bottom = ctx.depth.map(|d| d.depth_m);
    let inside = (0..s.xs.len()).all(|i| {
        let (x, y) = (s.xs[i], s.ys[i]);
        x >= 0.0
            && x <= d.width
            && y >= 0.0
            && y <= d.height
            && bottom.is_none_or(|b| s.zs[i] >= 0.0 && s.zs[i] <= b)
    });
    if !inside {
        return Some(Failure::OutOfDomain);
    }
    let zs = bottom.map(|_| &s.zs[..]);
    collides(ctx, s, zs).then_some(Failure::Collision)
}

/// Whether a path point lies in an obstacle's disc at that point's arrival time (MODEL.md
/// §5); with the points' depths `zs` (3-D, §19), only where the depth is in the obstacle's
/// range. Obstacle by obstacle, point by point, as the shader's `check_point` is compared.
pub fn collides(ctx: &Context, s: &Scratch, zs: Option<&[f64]>) -> bool {
    let Some(zs) = zs else {
        let (xs, ys, tau) = (&s.xs[..], &s.ys[..s.xs.len()], &s.tau[..s.xs.len()]);
        return ctx.discs.iter().any(|o| disc_hit(o, xs, ys, tau));
    };
    ctx.discs.iter().any(|o| {
        (0..s.xs.len()).any(|i| {
            if !o.spans(zs[i]) {
                return false;
            }
            let (c, r) = o.at(s.tau[i]);
            let (dx, dy) = (s.xs[i] - c[0], s.ys[i] - c[1]);
            dx * dx + dy * dy <= r * r
        })
    })
}

/// Whether some point `(xs[i], ys[i])` is in disc `o` at time `tau[i]`: 8 points at a time
/// without a branch, so that the test vectorises, stopping at the first group with a hit.
fn disc_hit(o: &MovingDisc, xs: &[f64], ys: &[f64], tau: &[f64]) -> bool {
    const G: usize = 8;
    let inside = |x: f64, y: f64, t: f64| {
        let (c, r) = o.at(t);
        let (dx, dy) = (x - c[0], y - c[1]);
        dx * dx + dy * dy <= r * r
    };
    let groups = xs
        .chunks_exact(G)
        .zip(ys.chunks_exact(G))
        .zip(tau.chunks_exact(G));
    for ((x, y), t) in groups {
        let mut hit = false;
        for l in 0..G {
            hit |= inside(x[l], y[l], t[l]);
        }
        if hit {
            return true;
        }
    }
    let rest = xs.len() - xs.len() % G;
    (rest..xs.len()).any(|i| inside(xs[i], ys[i], tau[i]))
}

/// What a path's dimension changes in its margins: the plane's (MODEL.md §3-6, [`Plane`])
/// or, with a depth coordinate, §19's ([`depth::Depth`]). [`margins`] is written once over
/// it; a measure that differs by dimension is a method here, each implementation beside
/// its own stages (see docs/ARCHITECTURE.md, "A stage generic over the dimension"). The
/// stages themselves are one function each, which reads the depths where the scenario
/// has them.
pub trait Dimension {
    /// The smallest `V^2 - c_perp^2`, ground speed and pitch-limit ratio over the segments
    /// timed ([`Margins`]).
    fn headway_margins(ctx: &Context, s: &Scratch) -> (f64, f64, f64);
    /// Path point `i`'s distance to the domain's edge, cells.
    fn domain_margin(ctx: &Context, s: &Scratch, i: usize) -> f64;
    /// Path point `i`'s distance to obstacle `o`'s edge where it counts, cells (infinite
    /// where it does not).
    fn obstacle_margin(o: &MovingDisc, s: &Scratch, i: usize, cell_m: f64) -> f64;
    /// Segment `i`'s midpoint's distance to land, cell widths.
    fn land_margin(ctx: &Context, s: &Scratch, i: usize) -> f64;
}

/// The plane: MODEL.md §3-6 as the stages above compute them.
pub struct Plane;

impl Dimension for Plane {
    fn headway_margins(ctx: &Context, s: &Scratch) -> (f64, f64, f64) {
        let v2 = |i: usize| match ctx.speeds {
            Some(_) => s.vs[i] * s.vs[i],
            None => ctx.speed_mps * ctx.speed_mps,
        };
        let (mut disc_min, mut g_min) = (f64::INFINITY, f64::INFINITY);
        for i in 0..s.mx.len() {
            if let Some((_, c_par, disc)) = headway(s, i, v2(i)) {
                disc_min = disc_min.min(disc);
                if disc >= 0.0 {
                    g_min = g_min.min(c_par + disc.sqrt());
                }
            }
        }
        (disc_min, g_min, f64::INFINITY)
    }

    fn domain_margin(ctx: &Context, s: &Scratch, i: usize) -> f64 {
        let (d, x, y) = (&ctx.domain, s.xs[i], s.ys[i]);
        x.abs()
            .min((d.width - x).abs())
            .min(y.abs())
            .min((d.height - y).abs())
    }

    fn obstacle_margin(o: &MovingDisc, s: &Scratch, i: usize, _cell_m: f64) -> f64 {
        let (c, r) = o.at(s.tau[i]);
        let (dx, dy) = (s.xs[i] - c[0], s.ys[i] - c[1]);
        ((dx * dx + dy * dy).sqrt() - r).abs()
    }

    fn land_margin(ctx: &Context, s: &Scratch, i: usize) -> f64 {
        let mid = [0.5 * (s.xs[i] + s.xs[i + 1]), 0.5 * (s.ys[i] + s.ys[i + 1])];
        ctx.field.land_margin(mid)
    }
}

/// Every stage for one path, leaving its points and times in `s`, in 2-D or 3-D alike;
/// reasons in §14's and §19's order: land, current too strong, too steep (these three
/// without a travel time: the vehicle cannot fly the path), out of domain, collision.
pub fn evaluate_path(ctx: &Context, cps: &[f64], s: &mut Scratch) -> Evaluation {
    sample_path(ctx, cps, s);
    let timed = time_path(ctx, s);
    let land = crosses_land(ctx, s, timed.is_some());
    let failed = |failure| Evaluation {
        failure: Some(failure),
        ..Evaluation::UNEVALUATED
    };
    if land {
        return failed(Failure::Land);
    }
    let Some((t, steep)) = timed else {
        return failed(Failure::CurrentTooStrong);
    };
    if steep {
        return failed(Failure::TooSteep);
    }
    let failure = check_path(ctx, s);
    let e = Evaluation {
        cost_s: if failure.is_none() { t } else { f64::INFINITY },
        travel_time_s: Some(t),
        failure,
        energy_wh: energy_wh(ctx, s, t),
    };
    within_limits(e, &ctx.endurance)
}

/// The energy of the path timed in `s` (travel time `t`), Wh (MODEL.md §21): `t P(V)` at
/// the scenario's speed, or `sum_i t_i P(V_i)` where speed is a gene; `None` without a
/// power model.
fn energy_wh(ctx: &Context, s: &Scratch, t: f64) -> Option<f64> {
    let p = ctx.endurance.power?;
    if ctx.speeds.is_none() {
        return ctx.endurance.energy_wh(t, ctx.speed_mps);
    }
    let joules: f64 = (s.dt.iter().zip(&s.vs))
        .map(|(dt, &v)| dt * p.watts(v))
        .sum();
    Some(joules / crate::model::endurance::J_PER_WH)
}

/// One path in full: its points (cells), arrival times and evaluation.
#[derive(Debug, Clone)]
pub struct PathTrace {
    pub points: Vec<[f64; 2]>,
    /// Each point's depth, metres, in a 3-D scenario (MODEL.md §19).
    pub depths_m: Option<Vec<f64>>,
    /// Arrival times; `None` where a segment is infeasible.
    pub times_s: Option<Vec<f64>>,
    /// Where speed is a gene (MODEL.md §21), each segment's through-water speed, m/s.
    pub speeds_mps: Option<Vec<f64>>,
    pub evaluation: Evaluation,
}

/// One path in full, points and times kept: for reports, figures and single paths, not
/// the population loop.
pub fn trace(ctx: &Context, cps: &[f64]) -> PathTrace {
    let mut s = Scratch::new(ctx);
    let evaluation = evaluate_path(ctx, cps, &mut s);
    PathTrace {
        points: s.xs.iter().zip(&s.ys).map(|(&x, &y)| [x, y]).collect(),
        depths_m: ctx.depth.is_some().then(|| s.zs.clone()),
        times_s: evaluation.travel_time_s.map(|_| s.tau.clone()),
        speeds_mps: ctx.speeds.is_some().then(|| s.vs.clone()),
        evaluation,
    }
}

/// The multi-threaded CPU evaluator.
pub struct CpuEvaluator {
    ctx: Context,
    /// Made at the first evaluation, so a context that only traces needs none.
    scratch: Option<ScratchPool>,
}

impl CpuEvaluator {
    pub fn new(scenario: &Scenario) -> CpuEvaluator {
        CpuEvaluator::from_context(Context::new(scenario))
    }

    pub fn from_context(ctx: Context) -> CpuEvaluator {
        CpuEvaluator { ctx, scratch: None }
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// Samples and times one path of `m` control points (cells).
    pub fn trace(&self, cps: &[f64]) -> PathTrace {
        trace(&self.ctx, cps)
    }
}

impl Evaluator for CpuEvaluator {
    fn describe(&self) -> String {
        format!("cpu ({} threads)", rayon::current_num_threads())
    }

    fn backend(&self) -> &'static str {
        "cpu"
    }

    fn control_points(&self) -> usize {
        self.ctx.m
    }

    fn set_scenario(&mut self, scenario: &Scenario) -> Result<(), EvalError> {
        check_rebind(self.ctx.m, scenario)?;
        self.ctx = Context::new(scenario);
        // Sized by the context (knots, obstacles): made again at the next evaluation.
        self.scratch = None;
        Ok(())
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        let m2 = self.ctx.dims() * self.ctx.m;
        check_buffer(cps, out.len(), self.ctx.m, self.ctx.dims())?;
        let ctx = &self.ctx;
        let scratch = self.scratch.get_or_insert_with(|| ScratchPool::new(ctx));
        out.par_chunks_mut(PATHS_PER_TASK)
            .zip(cps.par_chunks(PATHS_PER_TASK * m2))
            .for_each(|(out, cps)| {
                let mut s = scratch.get();
                for (e, path) in out.iter_mut().zip(cps.chunks_exact(m2)) {
                    *e = evaluate_path(ctx, path, &mut s);
                }
            });
        Ok(())
    }
}

/// How close a path comes to the places where rounding may decide its fate (MODEL.md §12):
/// the parity tests excuse a GPU/CPU disagreement only when one of these is small.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Smallest `| |K_i - mu(tau_i)| - varpi(tau_i) |` over points and obstacles, cells.
    pub obstacle_cells: f64,
    /// Smallest distance of a path point to the domain's edge, cells.
    pub domain_cells: f64,
    /// Smallest `V^2 - c_perp^2` over segments, (m/s)^2.
    pub headway_disc: f64,
    /// Smallest ground speed over segments, m/s.
    pub ground_speed: f64,
    /// Smallest distance of a segment midpoint to the edge of a grid cell with a land
    /// corner, in cell widths (MODEL.md §15); infinite without land.
    pub land_cells: f64,
    /// Smallest `| |dz| / (h tan(max_pitch)) - 1 |` over a 3-D path's segments (MODEL.md
    /// §19); infinite in 2-D.
    pub pitch_ratio: f64,
}

impl Margins {
    /// Whether the path is one MODEL.md §12 lets the backends disagree on.
    pub fn near_a_limit(&self) -> bool {
        self.obstacle_cells < 1e-3
            || self.domain_cells < 1e-3
            || self.headway_disc < 1e-3
            || self.ground_speed < MIN_GROUND_SPEED + 1e-3
            || self.land_cells < 1e-3
            || self.pitch_ratio < 1e-3
    }
}

/// The [`Margins`] of one path (cells of the `m` control points).
pub fn margins(ctx: &Context, cps: &[f64]) -> Margins {
    match ctx.depth {
        None => margins_in::<Plane>(ctx, cps),
        Some(_) => margins_in::<depth::Depth>(ctx, cps),
    }
}

/// [`margins`] in dimension `D`.
fn margins_in<D: Dimension>(ctx: &Context, cps: &[f64]) -> Margins {
    let mut s = Scratch::new(ctx);
    sample_path(ctx, cps, &mut s);
    let timed = time_path(ctx, &mut s).is_some();
    let (headway_disc, ground_speed, pitch_ratio) = D::headway_margins(ctx, &s);
    let points = s.xs.len();
    let domain_cells = (0..points)
        .map(|i| D::domain_margin(ctx, &s, i))
        .fold(f64::INFINITY, f64::min);
    let mut obstacle_cells = f64::INFINITY;
    if timed {
        let cell = ctx.domain.cell_size_m;
        for o in &ctx.discs {
            for i in 0..points {
                obstacle_cells = obstacle_cells.min(D::obstacle_margin(o, &s, i, cell));
            }
        }
    }
    let land_cells = (0..points - 1)
        .map(|i| D::land_margin(ctx, &s, i))
        .fold(f64::INFINITY, f64::min);
    Margins {
        obstacle_cells,
        domain_cells,
        headway_disc,
        ground_speed,
        land_cells,
        pitch_ratio,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MODEL.md §4's edge cases: a zero-length piece takes no time, a current across as strong
    /// as the vehicle or one against it that stops it is infeasible, NaN (land) is infeasible;
    /// and a still-water piece takes length / speed.
    #[test]
    fn piece_time_edge_cases() {
        let (v2, cell) = (2.0f64 * 2.0, 3000.0);
        assert_eq!(
            piece_time([0.0, 0.0], None, [1.0, 1.0], v2, cell),
            Some(0.0)
        );
        assert_eq!(
            piece_time([0.0, 0.0], None, [f64::NAN, 0.0], v2, cell),
            Some(0.0)
        );
        assert_eq!(piece_time([1.0, 0.0], None, [0.0, 2.5], v2, cell), None);
        assert_eq!(piece_time([1.0, 0.0], None, [-2.0, 0.0], v2, cell), None);
        assert_eq!(
            piece_time([1.0, 0.0], None, [-2.0 - 1e-12, 0.0], v2, cell),
            None
        );
        assert_eq!(
            piece_time([0.0, 1.0], None, [f64::NAN, f64::NAN], v2, cell),
            None
        );
        assert_eq!(
            piece_time([0.3, -0.4], None, [0.0, 0.0], v2, cell),
            Some(0.5 * cell / 2.0)
        );
        // Along the path at 1 m/s: ground speed 3 m/s.
        assert_eq!(
            piece_time([3.0, 0.0], None, [1.0, 0.0], v2, cell),
            Some(3.0 * cell / 3.0)
        );
    }
}
