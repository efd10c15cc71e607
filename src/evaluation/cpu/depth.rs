//! What depth adds to the stages of [`super`] (MODEL.md §19): the current at a depth, the
//! pitch limit, and the margins of [`Depth`]. A 2-D scenario never comes here, so its
//! numbers stay those of the 2-D stages bit for bit.
//!
//! Control points are `[x, y, z]` (cells, cells, metres positive down). The current is
//! horizontal: the analytic field's value scaled by `exp(-z / H)` where the scenario has a
//! decay depth, plus a z-level grid's, linear between its levels (`Levels`); a segment's
//! direction is 3-D ([`super::piece_time`] with `dz`).

use crate::evaluation::context::{Context, Scratch};
use crate::model::scenario::MovingDisc;

use super::{Dimension, piece_time};

/// `z` held to `[0, depth_m]`, a micrometre short of the bottom: a spline point is a
/// weighted sum of control points, and of depths all at the bottom it can round a hair
/// below it, out of the domain.
pub fn clamp_depth(z: f64, depth_m: f64) -> f64 {
    z.clamp(0.0, depth_m - 1e-6)
}

/// Whether a piece climbs or dives more steeply than the vehicle can:
/// `|dz| > h tan(max_pitch)` (MODEL.md §19), tested squared (both sides are >= 0), with
/// `tan2 = tan(max_pitch)^2`.
#[inline]
pub fn too_steep(dx: f64, dy: f64, dz: f64, cell_m: f64, tan2: f64) -> bool {
    dz * dz > (dx * dx + dy * dy) * cell_m * cell_m * tan2
}

/// `tan(max_pitch)^2` for [`too_steep`], infinite (no limit) without depth.
pub fn tan2_pitch(ctx: &Context) -> f64 {
    ctx.depth.map_or(f64::INFINITY, |d| d.tan_pitch().powi(2))
}

/// The current at midpoint `mid` (cells), depth `z` (m), time `t` from the field's part `a`
/// there and then (MODEL.md §19): `a` scaled by the decay with depth, plus a z-level grid's,
/// linear between its levels; `None` where that grid has none (land, or below its deepest
/// level).
#[inline]
pub fn current(ctx: &Context, t: f64, mid: [f64; 2], z: f64, a: [f64; 2]) -> Option<[f64; 2]> {
    let f = ctx.depth.map_or(1.0, |d| d.decay(z));
    let g = match ctx.levels.as_deref() {
        None => [0.0, 0.0],
        Some(l) => l.sample(t, mid, z)?,
    };
    Some([a[0] * f + g[0], a[1] * f + g[1]])
}

/// A path with depth (MODEL.md §19): the stages above, for [`super::evaluate_path`] and
/// [`super::margins`], with §19's own margins: an obstacle's depth range and the floor
/// (metres, in cells), the pitch limit, and a z-level grid's land.
pub struct Depth;

impl Dimension for Depth {
    fn headway_margins(ctx: &Context, s: &Scratch) -> (f64, f64, f64) {
        let cell = ctx.domain.cell_size_m;
        let tan = ctx.depth.map_or(f64::INFINITY, |d| d.tan_pitch());
        let (mut disc_min, mut g_min, mut pitch) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for i in 0..s.dt.len() {
            let v2 = match ctx.speeds {
                Some(_) => s.vs[i] * s.vs[i],
                None => ctx.speed_mps * ctx.speed_mps,
            };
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
            if piece_time([dx, dy], Some(dz), [s.cu[i], s.cv[i]], v2, cell).is_none() {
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
