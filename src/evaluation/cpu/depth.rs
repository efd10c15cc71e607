//! 3-D paths (MODEL.md §19): the stages of [`super`] with a depth coordinate. A 2-D
//! scenario never comes here, so its numbers stay those of the 2-D stages bit for bit.
//!
//! Control points are `[x, y, z]` (cells, cells, metres positive down). The current is
//! horizontal: the analytic field's value scaled by `exp(-z / H)` where the scenario has a
//! decay depth, plus a z-level grid's, linear between its levels (`Levels`); a segment's direction is 3-D, so only the part of the current along it
//! helps (`c_par = c . d`) and the rest must be cancelled (`c_perp^2 = |c|^2 - c_par^2`).

use crate::evaluation::Failure;
use crate::evaluation::context::{Context, Scratch};
use crate::model::scenario::MovingDisc;

use super::{Dimension, MIN_GROUND_SPEED};

/// `z` held to `[0, depth_m]`, a micrometre short of the bottom: a spline point is a
/// weighted sum of control points, and of depths all at the bottom it can round a hair
/// below it, out of the domain.
pub fn clamp_depth(z: f64, depth_m: f64) -> f64 {
    z.clamp(0.0, depth_m - 1e-6)
}

/// MODEL.md §4 with §19's 3-D direction, for one straight piece of `(dx, dy)` cells and
/// `dz` metres in the horizontal current `c` (m/s) at its midpoint: its time in seconds,
/// `None` when the current leaves no headway. A zero-length piece takes no time.
#[inline]
pub fn piece_time(dx: f64, dy: f64, dz: f64, c: [f64; 2], v2: f64, cell_m: f64) -> Option<f64> {
    let (hx, hy) = (dx * cell_m, dy * cell_m);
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

/// Whether a piece climbs or dives more steeply than the vehicle can:
/// `|dz| > h tan(max_pitch)` (MODEL.md §19), tested squared (both sides are >= 0), with
/// `tan2 = tan(max_pitch)^2`.
#[inline]
pub fn too_steep(dx: f64, dy: f64, dz: f64, cell_m: f64, tan2: f64) -> bool {
    dz * dz > (dx * dx + dy * dy) * cell_m * cell_m * tan2
}

/// Stage 2: the current at every segment's midpoint (scaled for its depth), each segment's
/// time and the arrival times: the travel time and whether some segment is too steep (the
/// pitch test rides along, one pass for both), or `None` at the first segment the current
/// leaves no headway on. A time-varying field takes each segment's current when the vehicle
/// passes its midpoint (one predictor step, MODEL.md §15), as in 2-D.
pub fn time_path(ctx: &Context, s: &mut Scratch) -> Option<(f64, bool)> {
    let n = s.dt.len();
    let v2 = ctx.speed_mps * ctx.speed_mps;
    let cell = ctx.domain.cell_size_m;
    for i in 0..n {
        s.mx[i] = 0.5 * (s.xs[i] + s.xs[i + 1]);
        s.my[i] = 0.5 * (s.ys[i] + s.ys[i + 1]);
        s.mz[i] = 0.5 * (s.zs[i] + s.zs[i + 1]);
    }
    let levels = ctx.levels.as_deref();
    let steady = ctx.field.is_steady() && levels.is_none_or(|l| l.is_steady());
    if steady {
        ctx.field
            .velocities(0.0, &s.mx, &s.my, &mut s.cu, &mut s.cv);
    }
    let decay = |z: f64| ctx.depth.map_or(1.0, |d| d.decay(z));
    // The grid's part at a midpoint and time (NaN over land, which no piece can cross).
    let gridded = |t: f64, mid: [f64; 2], z: f64| match levels {
        None => [0.0, 0.0],
        Some(l) => l.sample(t, mid, z).unwrap_or([f64::NAN, f64::NAN]),
    };
    let tan2 = ctx.depth.map_or(f64::INFINITY, |d| d.tan_pitch().powi(2));
    let mut steep = false;
    let mut t = 0.0;
    s.tau[0] = 0.0;
    for i in 0..n {
        let (dx, dy, dz) = (
            s.xs[i + 1] - s.xs[i],
            s.ys[i + 1] - s.ys[i],
            s.zs[i + 1] - s.zs[i],
        );
        let (f, z, mid) = (decay(s.mz[i]), s.mz[i], [s.mx[i], s.my[i]]);
        let at = |t: f64, analytic: [f64; 2]| {
            let g = gridded(t, mid, z);
            [analytic[0] * f + g[0], analytic[1] * f + g[1]]
        };
        let c = if steady {
            at(0.0, [s.cu[i], s.cv[i]])
        } else {
            let first = at(t, ctx.field.velocity(t, mid));
            let guess = piece_time(dx, dy, dz, first, v2, cell)?;
            let t_mid = t + 0.5 * guess;
            at(t_mid, ctx.field.velocity(t_mid, mid))
        };
        [s.cu[i], s.cv[i]] = c;
        s.dt[i] = piece_time(dx, dy, dz, c, v2, cell)?;
        steep |= too_steep(dx, dy, dz, cell, tan2);
        t += s.dt[i];
        s.tau[i + 1] = t;
    }
    Some((t, steep))
}

/// A path with depth (MODEL.md §19): the stages above, for [`super::evaluate_path`] and
/// [`super::margins`], with §19's own margins: an obstacle's depth range and the floor
/// (metres, in cells), the pitch limit, and a z-level grid's land.
pub struct Depth;

impl Dimension for Depth {
    fn sample_path(ctx: &Context, cps: &[f64], s: &mut Scratch) {
        super::sample_path(ctx, cps, s)
    }

    fn time_path(ctx: &Context, s: &mut Scratch) -> Option<(f64, bool)> {
        time_path(ctx, s)
    }

    fn crosses_land(ctx: &Context, s: &Scratch, timed: bool) -> bool {
        super::crosses_land(ctx, s, timed)
    }

    fn check_path(ctx: &Context, s: &Scratch) -> Option<Failure> {
        super::check_path(ctx, s)
    }

    fn headway_margins(ctx: &Context, s: &Scratch) -> (f64, f64, f64) {
        let (v2, cell) = (ctx.speed_mps * ctx.speed_mps, ctx.domain.cell_size_m);
        let tan = ctx.depth.map_or(f64::INFINITY, |d| d.tan_pitch());
        let (mut disc_min, mut g_min, mut pitch) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for i in 0..s.dt.len() {
            let (dx, dy, dz) = (
                s.xs[i + 1] - s.xs[i],
                s.ys[i + 1] - s.ys[i],
                s.zs[i + 1] - s.zs[i],
            );
            let h = dx.hypot(dy) * cell;
            if h > 0.0 {
                pitch = pitch.min((dz.abs() / (h * tan) - 1.0).abs());
            }
            let len = (h * h + dz * dz).sqrt();
            if len > 0.0 {
                let c = [s.cu[i], s.cv[i]];
                let c_par = (c[0] * dx + c[1] * dy) * cell / len;
                let disc = v2 - (c[0] * c[0] + c[1] * c[1] - c_par * c_par).max(0.0);
                disc_min = disc_min.min(disc);
                if disc >= 0.0 {
                    g_min = g_min.min(c_par + disc.sqrt());
                }
            }
            // time_path stops at the first segment the current leaves no headway on: the
            // currents after it were never taken.
            if piece_time(dx, dy, dz, [s.cu[i], s.cv[i]], v2, cell).is_none() {
                break;
            }
        }
        (disc_min, g_min, pitch)
    }

    fn domain_margin(ctx: &Context, s: &Scratch, i: usize) -> f64 {
        let (dm, last) = (&ctx.domain, s.xs.len() - 1);
        let (x, y) = (s.xs[i], s.ys[i]);
        let xy = x
            .abs()
            .min((dm.width - x).abs())
            .min(y.abs())
            .min((dm.height - y).abs());
        // S and D are at their depths exactly in f32 too; a path point between them is
        // the weights' sum.
        let z = s.zs[i];
        let bottom = ctx.depth.map_or(0.0, |d| d.depth_m);
        let zm = if i == 0 || i == last {
            f64::INFINITY
        } else {
            z.abs().min((bottom - z).abs()) / dm.cell_size_m
        };
        xy.min(zm)
    }

    fn obstacle_margin(o: &MovingDisc, s: &Scratch, i: usize, cell_m: f64) -> f64 {
        let (c, r) = o.at(s.tau[i]);
        let dist = (s.xs[i] - c[0]).hypot(s.ys[i] - c[1]);
        let mut m = f64::INFINITY;
        if o.spans(s.zs[i]) {
            m = m.min((dist - r).abs());
        }
        if let Some([top, bottom]) = o.depth_m
            && dist <= r
        {
            let z = s.zs[i];
            m = m.min((z - top).abs().min((z - bottom).abs()) / cell_m);
        }
        m
    }

    fn land_margin(ctx: &Context, s: &Scratch, i: usize) -> f64 {
        let Some(l) = ctx.levels.as_deref() else {
            return f64::INFINITY;
        };
        let mid = [0.5 * (s.xs[i] + s.xs[i + 1]), 0.5 * (s.ys[i] + s.ys[i + 1])];
        l.land_margin(mid, 0.5 * (s.zs[i] + s.zs[i + 1]), ctx.domain.cell_size_m)
    }
}

/// [`super::walk`] in 3-D: times the pieces of the polyline `points` (cells) at `depths`
/// (m) one after another from `t0`, each in the current at its midpoint and depth when the
/// vehicle passes it (one predictor step on a time-varying field, MODEL.md §15; `clock`
/// added to the field's time). `each(i, t, dt)` sees every piece with its start time and
/// duration and may end the walk (`Break`). Returns the time reached, or the first piece
/// that cannot be flown and why (`land`, `current_too_strong`, `too_steep`), which `each`
/// does not see: a mission's flight, in 3-D.
pub fn walk(
    ctx: &Context,
    points: &[[f64; 2]],
    depths: &[f64],
    clock: f64,
    t0: f64,
    mut each: impl FnMut(usize, f64, f64) -> std::ops::ControlFlow<()>,
) -> Result<f64, (usize, Failure)> {
    let (v2, cell) = (ctx.speed_mps * ctx.speed_mps, ctx.domain.cell_size_m);
    let tan2 = ctx.depth.map_or(f64::INFINITY, |d| d.tan_pitch().powi(2));
    let decay = |z: f64| ctx.depth.map_or(1.0, |d| d.decay(z));
    // A steady field gives the predictor's second look the first one's value: skip it.
    let steady = ctx.field.is_steady() && ctx.levels.as_deref().is_none_or(|l| l.is_steady());
    let mut t = t0;
    for i in 0..points.len().saturating_sub(1) {
        let (a, b) = (points[i], points[i + 1]);
        let (dx, dy, dz) = (b[0] - a[0], b[1] - a[1], depths[i + 1] - depths[i]);
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        let z = 0.5 * (depths[i] + depths[i + 1]);
        // The current at the midpoint at time `s`, `None` where there is none (land, or
        // below the deepest level).
        let at = |s: f64| {
            let c = ctx.field.velocity(s, mid);
            let g = match ctx.levels.as_deref() {
                None => [0.0, 0.0],
                Some(l) => l.sample(s, mid, z)?,
            };
            Some([c[0] * decay(z) + g[0], c[1] * decay(z) + g[1]])
        };
        let Some(first) = at(clock + t) else {
            return Err((i, Failure::Land));
        };
        let timed = piece_time(dx, dy, dz, first, v2, cell).and_then(|guess| {
            if steady {
                return Some(guess);
            }
            let c = at(clock + t + 0.5 * guess)?;
            piece_time(dx, dy, dz, c, v2, cell)
        });
        let Some(dt) = timed else {
            return Err((i, Failure::CurrentTooStrong));
        };
        if too_steep(dx, dy, dz, cell, tan2) {
            return Err((i, Failure::TooSteep));
        }
        if each(i, t, dt).is_break() {
            return Ok(t);
        }
        t += dt;
    }
    Ok(t)
}
