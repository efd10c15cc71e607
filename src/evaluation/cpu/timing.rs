//! Stage 2, the path's timing (MODEL.md §4, §15, §19), once for the plane and for depth:
//! the current at every piece's midpoint, each piece's time and the arrival times.
//!
//! [`walk`] is the one sequential loop: the evaluator's time-varying and 3-D paths, the
//! lattice's and the layers' edges, the refinement's moved legs and a mission's flight all
//! go through it, so the rule for when a piece takes its current lives here alone. A steady
//! 2-D path, the population's common case, takes the same numbers in a batch that
//! vectorises ([`segment_currents`], [`segment_times`], [`arrival_times`]), as the shader
//! takes its segments in parallel.

use std::ops::ControlFlow;

use super::{MIN_GROUND_SPEED, depth};
use crate::evaluation::Failure;
use crate::evaluation::context::{Context, Scratch};

/// Stage 2a: each segment's midpoint and the current there, all at `t_s` seconds (a steady
/// field ignores the time). Shader: `current_at` of each segment's midpoint.
pub fn segment_currents(ctx: &Context, s: &mut Scratch, t_s: f64) {
    let n = s.mx.len();
    for i in 0..n {
        s.mx[i] = 0.5 * (s.xs[i] + s.xs[i + 1]);
        s.my[i] = 0.5 * (s.ys[i] + s.ys[i + 1]);
    }
    ctx.field
        .velocities(t_s, &s.mx, &s.my, &mut s.cu, &mut s.cv);
}

/// Stage 2b: the ground-velocity solve of MODEL.md §4 for every segment in the currents of
/// [`segment_currents`], into `t_i`; `None` when a segment is infeasible. Shader:
/// `segment_time`.
///
/// Every segment is solved, without a branch, so that the loop vectorises (on AVX2 where
/// the processor has it, [`crate::simd`]).
pub fn segment_times(ctx: &Context, s: &mut Scratch) -> Option<()> {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the processor has AVX2, as just checked.
        return unsafe { segment_times_avx2(ctx, s) };
    }
    segment_times_lanes(ctx, s)
}

/// [`segment_times`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn segment_times_avx2(ctx: &Context, s: &mut Scratch) -> Option<()> {
    segment_times_lanes(ctx, s)
}

#[inline(always)]
fn segment_times_lanes(ctx: &Context, s: &mut Scratch) -> Option<()> {
    let v2 = ctx.speed_mps * ctx.speed_mps;
    let cell = ctx.domain.cell_size_m;
    let n = s.dt.len();
    let (xs, ys) = (&s.xs[..n + 1], &s.ys[..n + 1]);
    let (cu, cv, dt) = (&s.cu[..n], &s.cv[..n], &mut s.dt[..n]);
    // The loop, monomorphised for each: MODEL.md §21's speed per segment, or one speed.
    #[inline(always)]
    fn lanes(
        (xs, ys, cu, cv): (&[f64], &[f64], &[f64], &[f64]),
        dt: &mut [f64],
        cell: f64,
        v2: impl Fn(usize) -> f64,
    ) -> Option<()> {
        let mut feasible = true;
        for i in 0..dt.len() {
            let (dx, dy) = (xs[i + 1] - xs[i], ys[i + 1] - ys[i]);
            let (t, ok) = plane_time_lane(dx, dy, cu[i], cv[i], v2(i), cell);
            dt[i] = t;
            feasible &= ok;
        }
        feasible.then_some(())
    }
    match ctx.speeds {
        Some(_) => {
            let vs = &s.vs[..n];
            lanes((xs, ys, cu, cv), dt, cell, |i| vs[i] * vs[i])
        }
        None => lanes((xs, ys, cu, cv), dt, cell, |_| v2),
    }
}

/// The plane's [`piece_time`] without branches, so that a loop of it vectorises: the time,
/// and whether the piece is feasible (the time is meaningless where it is not).
#[inline(always)]
fn plane_time_lane(dx: f64, dy: f64, cu: f64, cv: f64, v2: f64, cell_m: f64) -> (f64, bool) {
    let len = (dx * dx + dy * dy).sqrt();
    let (ux, uy) = (dx / len, dy / len);
    let c_par = cu * ux + cv * uy;
    let c_perp = cu * uy - cv * ux;
    let disc = v2 - c_perp * c_perp;
    let g = c_par + disc.sqrt();
    let zero = len <= 0.0;
    // `>=` and `>` are false for NaN: a NaN current (land) is infeasible.
    let ok = zero | ((disc >= 0.0) & (g > MIN_GROUND_SPEED));
    let t = if zero { 0.0 } else { len * cell_m / g };
    (t, ok)
}

/// MODEL.md §4 for one straight piece of `d = (dx, dy)` cells and, on a path with depth,
/// `dz` metres (§19), in the horizontal current `c` (m/s) at its midpoint, with `v2` the
/// squared water speed: its time in seconds, `None` when it is infeasible (NaN, land,
/// included). A zero-length piece takes no time.
///
/// In 3-D only the part of the current along the piece's direction helps (`c_par = c . d`)
/// and the rest must be cancelled (`c_perp^2 = |c|^2 - c_par^2`). In the plane that is the
/// cross product the shader and [`segment_times`] take, which rounds differently from
/// `|c|^2 - c_par^2` at `dz = 0`: each dimension keeps its own so that its numbers stay the
/// shader's and the batch's.
#[inline]
pub fn piece_time(d: [f64; 2], dz: Option<f64>, c: [f64; 2], v2: f64, cell_m: f64) -> Option<f64> {
    let Some(dz) = dz else {
        let (t, ok) = plane_time_lane(d[0], d[1], c[0], c[1], v2, cell_m);
        return ok.then_some(t);
    };
    let (hx, hy) = (d[0] * cell_m, d[1] * cell_m);
    let len = (hx * hx + hy * hy + dz * dz).sqrt();
    if len <= 0.0 {
        return Some(0.0);
    }
    let c_par = (c[0] * hx + c[1] * hy) / len;
    // |c|^2 - c_par^2 >= 0 exactly; rounding may take a hair off it.
    let c_perp2 = (c[0] * c[0] + c[1] * c[1] - c_par * c_par).max(0.0);
    let disc = v2 - c_perp2;
    if disc < 0.0 || disc.is_nan() {
        return None;
    }
    let g = c_par + disc.sqrt();
    if g <= MIN_GROUND_SPEED || g.is_nan() {
        return None;
    }
    Some(len / g)
}

/// Stage 2c: the arrival times `tau_i = t_1 + ... + t_i` and the travel time. Shader: the
/// scan of each tile of segment times plus the running carry (in f64 here, summed in path
/// order; the shader's tree order in f32 differs only by rounding).
pub fn arrival_times(s: &mut Scratch) -> f64 {
    let mut t = 0.0;
    s.tau[0] = 0.0;
    for i in 0..s.dt.len() {
        t += s.dt[i];
        s.tau[i + 1] = t;
    }
    t
}

/// Stage 2: the path's timing into `s` (currents, segment times, arrival times). Returns the
/// travel time and whether some segment is too steep (§19's pitch limit, which rides along:
/// one pass for both), or `None` at the first segment that cannot be flown.
///
/// A steady 2-D path takes its currents in one batch and its times in lanes; any other path
/// is walked in order ([`walk`]): with a time-varying field segment `i`'s current is taken
/// when the vehicle passes its midpoint (MODEL.md §15's predictor step from `tau_{i-1}`).
pub fn time_path(ctx: &Context, s: &mut Scratch) -> Option<(f64, bool)> {
    let three_d = ctx.depth.is_some();
    if !three_d && ctx.field.is_steady() {
        segment_currents(ctx, s, 0.0);
        segment_times(ctx, s)?;
        return Some((arrival_times(s), false));
    }
    let n = s.dt.len();
    for i in 0..n {
        s.mx[i] = 0.5 * (s.xs[i] + s.xs[i + 1]);
        s.my[i] = 0.5 * (s.ys[i] + s.ys[i + 1]);
        if three_d {
            s.mz[i] = 0.5 * (s.zs[i] + s.zs[i + 1]);
        }
    }
    s.tau[0] = 0.0;
    let pieces = Pieces {
        mz: three_d.then(|| &s.mz[..n]),
        vs: ctx.speeds.as_ref().map(|_| &s.vs[..n]),
        ..Pieces::first(n, &s.mx, &s.my, &mut s.cu, &mut s.cv)
    };
    let (xs, ys, zs) = (&s.xs, &s.ys, &s.zs);
    let delta = |i: usize| {
        let dz = if three_d { zs[i + 1] - zs[i] } else { 0.0 };
        ([xs[i + 1] - xs[i], ys[i + 1] - ys[i]], dz)
    };
    let (cell, tan2) = (ctx.domain.cell_size_m, depth::tan2_pitch(ctx));
    let mut steep = false;
    let (dt, tau) = (&mut s.dt, &mut s.tau);
    let t = walk(ctx, pieces, 0.0, 0.0, delta, |i, t, d| {
        dt[i] = d;
        tau[i + 1] = t + d;
        if three_d {
            let ([dx, dy], dz) = delta(i);
            steep |= depth::too_steep(dx, dy, dz, cell, tan2);
        }
        ControlFlow::Continue(())
    })
    .ok()?;
    Some((t, steep))
}

/// The midpoints of a polyline's pieces (cells) and, on a path with depth, their depths
/// (m), with the buffers the currents found there are written to, for [`walk`]; where
/// speed is a gene, each piece's through-water speed (m/s; else the scenario's).
pub struct Pieces<'a> {
    pub mx: &'a [f64],
    pub my: &'a [f64],
    pub mz: Option<&'a [f64]>,
    pub vs: Option<&'a [f64]>,
    pub cu: &'a mut [f64],
    pub cv: &'a mut [f64],
}

impl<'a> Pieces<'a> {
    /// The first `n` pieces of these buffers (midpoints `mx, my`, currents `cu, cv`), in
    /// the plane; set `mz` for depths.
    pub fn first(
        n: usize,
        mx: &'a [f64],
        my: &'a [f64],
        cu: &'a mut [f64],
        cv: &'a mut [f64],
    ) -> Pieces<'a> {
        Pieces {
            mx: &mx[..n],
            my: &my[..n],
            mz: None,
            vs: None,
            cu: &mut cu[..n],
            cv: &mut cv[..n],
        }
    }
}

/// Times the pieces of a polyline one after another (MODEL.md §4, §15 and §19): the one loop
/// behind every sequential timing. Piece `i` goes `delta(i) = ((dx, dy) cells, dz metres)`
/// with its midpoint at `(mx[i], my[i])` (and depth `mz[i]` on a path with depth, else `dz`
/// is not read). Its current is written to `(cu[i], cv[i])`: all in one batch when the
/// field is steady, else the one at the time the vehicle passes the midpoint, found by one
/// predictor step from `clock + t` for `t` the time reached from `t0`. In 3-D the current is
/// the field's scaled for the depth plus a z-level grid's ([`depth::current`]).
///
/// `each(i, t, dt)` sees every piece with the time it starts and its duration, and may end
/// the walk there (`Break`). Returns the time reached (at a `Break`, the time the breaking
/// piece starts), or the first piece that cannot be crossed and why, which `each` does not
/// see: `Land` where a z-level grid has no current at the midpoint's depth, else
/// `CurrentTooStrong` (a 2-D field's land is NaN, a current no piece can cross: the caller
/// names it, [`crate::planning::mission::fly`] does). The pitch limit is the caller's
/// ([`depth::too_steep`]).
pub fn walk(
    ctx: &Context,
    pieces: Pieces<'_>,
    clock: f64,
    t0: f64,
    delta: impl Fn(usize) -> ([f64; 2], f64),
    mut each: impl FnMut(usize, f64, f64) -> ControlFlow<()>,
) -> Result<f64, (usize, Failure)> {
    let Pieces {
        mx,
        my,
        mz,
        vs,
        cu,
        cv,
    } = pieces;
    let levels = mz.and(ctx.levels.as_deref());
    let steady = ctx.field.is_steady() && levels.is_none_or(|l| l.is_steady());
    if steady {
        ctx.field.velocities(0.0, mx, my, cu, cv);
    }
    // Past the forecast's last frame the predictor's second look is the first one's value
    // (a z-level grid that varies in time is looked at twice always).
    let held_after = match levels {
        Some(l) if !l.is_steady() => f64::INFINITY,
        _ => ctx.field.held_after_s(),
    };
    let v2_fixed = ctx.speed_mps * ctx.speed_mps;
    let cell = ctx.domain.cell_size_m;
    // The current at piece `i` from the field's part `a` at `t`; `None` where a z-level grid
    // has none.
    let at = |i: usize, t: f64, a: [f64; 2]| match mz {
        None => Some(a),
        Some(z) => depth::current(ctx, t, [mx[i], my[i]], z[i], a),
    };
    let mut t = t0;
    for i in 0..mx.len() {
        let (d, dz) = delta(i);
        let dz = mz.map(|_| dz);
        let v2 = vs.map_or(v2_fixed, |v| v[i] * v[i]);
        let c = if steady {
            at(i, 0.0, [cu[i], cv[i]])
        } else {
            // One predictor step (MODEL.md §15): the time the piece would take in the
            // current met at its start says when the vehicle passes the midpoint, and the
            // current there and then times it. Infeasible when either step is.
            let now = clock + t;
            let (mut land, mut headway, mut then) = (false, false, now);
            let (first, second) = ctx.field.velocity_then(now, [mx[i], my[i]], &mut |a| {
                let Some(c) = at(i, now, a) else {
                    land = true;
                    return None;
                };
                let guess = piece_time(d, dz, c, v2, cell)?;
                headway = true;
                then = now + 0.5 * guess;
                (now <= held_after).then_some(then)
            });
            if land {
                return Err((i, Failure::Land));
            }
            if !headway {
                return Err((i, Failure::CurrentTooStrong));
            }
            match second {
                Some(a) => Some(at(i, then, a).unwrap_or([f64::NAN; 2])),
                None => at(i, now, first),
            }
        };
        // A z-level grid's land in a steady field: NaN written, as a 2-D field's land is.
        [cu[i], cv[i]] = c.unwrap_or([f64::NAN; 2]);
        if c.is_none() {
            return Err((i, Failure::Land));
        }
        let Some(dt) = piece_time(d, dz, [cu[i], cv[i]], v2, cell) else {
            return Err((i, Failure::CurrentTooStrong));
        };
        if each(i, t, dt).is_break() {
            return Ok(t);
        }
        t += dt;
    }
    Ok(t)
}

/// The buffers [`walk_polyline`] finds a polyline's midpoints and currents in, kept by a
/// caller that walks many (the layers' edges), so that no walk allocates.
#[derive(Debug, Default)]
pub struct PolylineBuf {
    mx: Vec<f64>,
    my: Vec<f64>,
    mz: Vec<f64>,
    cu: Vec<f64>,
    cv: Vec<f64>,
}

impl PolylineBuf {
    /// Piece `i`'s midpoint (cells) in the last walk.
    pub fn midpoint(&self, i: usize) -> [f64; 2] {
        [self.mx[i], self.my[i]]
    }
}

/// [`walk`] along the polyline `points` (cells), at `depths` (m, one per point) on a path
/// with depth, at the scenario's speed or at `speeds` (m/s, one per piece, MODEL.md §21):
/// the midpoints found here, into `buf`, and §19's pitch limit tested on each piece after it
/// is timed and before `each` sees it (`TooSteep`). What a mission flies and the layers'
/// edges are.
#[allow(clippy::too_many_arguments)] // A polyline's parts, and the walk's own.
pub fn walk_polyline(
    ctx: &Context,
    points: &[[f64; 2]],
    depths: Option<&[f64]>,
    speeds: Option<&[f64]>,
    buf: &mut PolylineBuf,
    clock: f64,
    t0: f64,
    mut each: impl FnMut(usize, f64, f64) -> ControlFlow<()>,
) -> Result<f64, (usize, Failure)> {
    let n = points.len().saturating_sub(1);
    let PolylineBuf { mx, my, mz, cu, cv } = buf;
    let mid = |i: usize, k: usize| 0.5 * (points[i][k] + points[i + 1][k]);
    mx.clear();
    mx.extend((0..n).map(|i| mid(i, 0)));
    my.clear();
    my.extend((0..n).map(|i| mid(i, 1)));
    mz.clear();
    if let Some(d) = depths {
        mz.extend((0..n).map(|i| 0.5 * (d[i] + d[i + 1])));
    }
    cu.resize(n, 0.0);
    cv.resize(n, 0.0);
    let pieces = Pieces {
        mz: depths.map(|_| &mz[..]),
        vs: speeds,
        ..Pieces::first(n, mx, my, cu, cv)
    };
    let z = |i: usize| depths.map_or(0.0, |d| d[i]);
    let delta = |i: usize| {
        let (a, b) = (points[i], points[i + 1]);
        ([b[0] - a[0], b[1] - a[1]], z(i + 1) - z(i))
    };
    let (cell, tan2) = (ctx.domain.cell_size_m, depth::tan2_pitch(ctx));
    let mut steep = None;
    let walked = walk(ctx, pieces, clock, t0, delta, |i, t, dt| {
        let ([dx, dy], dz) = delta(i);
        if depths.is_some() && depth::too_steep(dx, dy, dz, cell, tan2) {
            steep = Some(i);
            return ControlFlow::Break(());
        }
        each(i, t, dt)
    })?;
    match steep {
        Some(i) => Err((i, Failure::TooSteep)),
        None => Ok(walked),
    }
}
