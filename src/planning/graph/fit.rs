//! Path geometry for the baseline: polylines resampled by arc length and subdivided, and
//! the least-squares fit of a spline family to a polyline.

use nalgebra::{DMatrix, DVector};

use crate::evaluation::context::Context;

/// `legs - 1` waypoints evenly spaced by arc length along the polyline `points` (`D` = 2,
/// or 3 for `[x, y, z]` with the depth in the plane's unit, as the baseline's refinement
/// takes it), its ends excluded: the free control points of a degree-1 family with `legs`
/// legs.
pub fn resample<const D: usize>(points: &[[f64; D]], legs: usize) -> Vec<f64> {
    let cum = arc_lengths(points);
    let total = cum.last().copied().unwrap_or(0.0);
    (1..legs)
        .flat_map(|j| at_length(points, &cum, total * j as f64 / legs as f64))
        .collect()
}

/// A leg's length: `hypot` in the plane (as the evaluator measures it), the root of the
/// squares' sum in 3-D.
fn leg_length<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    if D == 2 {
        (b[0] - a[0]).hypot(b[1] - a[1])
    } else {
        let d: f64 = (0..D).map(|c| (b[c] - a[c]).powi(2)).sum();
        d.sqrt()
    }
}

/// The cumulative lengths along `points` (cells), from 0 at the first: one per point.
pub(crate) fn arc_lengths<const D: usize>(points: &[[f64; D]]) -> Vec<f64> {
    let mut cum = vec![0.0];
    for w in points.windows(2) {
        let l = leg_length(&w[0], &w[1]);
        cum.push(cum[cum.len() - 1] + l);
    }
    cum
}

fn at_length<const D: usize>(points: &[[f64; D]], cum: &[f64], s: f64) -> [f64; D] {
    let i = cum.partition_point(|&c| c <= s).clamp(1, points.len() - 1);
    let l = cum[i] - cum[i - 1];
    let f = if l > 0.0 { (s - cum[i - 1]) / l } else { 0.0 };
    let (a, b) = (points[i - 1], points[i]);
    std::array::from_fn(|c| a[c] + f * (b[c] - a[c]))
}

/// The waypoints (`D` coordinates each) of a polyline with twice the legs and the same
/// shape (a midpoint inserted in every leg).
pub fn subdivide<const D: usize>(start: [f64; D], waypoints: &[f64], goal: [f64; D]) -> Vec<f64> {
    let mut pts = vec![start];
    pts.extend(
        waypoints
            .chunks(D)
            .map(|p| std::array::from_fn::<f64, D, _>(|c| p[c])),
    );
    pts.push(goal);
    let mut out = Vec::new();
    for (i, w) in pts.windows(2).enumerate() {
        if i > 0 {
            out.extend_from_slice(&w[0]);
        }
        out.extend((0..D).map(|c| (w[0][c] + w[1][c]) / 2.0));
    }
    out
}

/// The least-squares fit of a spline family's `m` free control points to a polyline: the
/// family's sample points `u_i` matched to the polyline's points at arc-length fraction
/// `u_i` (S and D are fixed). With `depths` (m, one per point, MODEL.md §19) the depths at
/// the same horizontal arc-length fractions are fitted too, S's and D's depths fixed, and
/// the control points are `[x, y, z]`.
pub fn fit_spline(ctx: &Context, polyline: &[[f64; 2]], depths: Option<&[f64]>) -> Vec<f64> {
    let table = &ctx.table;
    let (m, k) = (ctx.m, table.degree + 1);
    let n = table.samples();
    let cum = arc_lengths(polyline);
    let total = cum.last().copied().unwrap_or(0.0);
    let params = crate::model::spline::sample_parameters(n - 2);
    let dims = if depths.is_some() { 3 } else { 2 };
    let (zs, zg) = ctx.depth.map_or((0.0, 0.0), |d| (d.start_m, d.goal_m));
    let (start, goal) = (
        [ctx.start[0], ctx.start[1], zs],
        [ctx.goal[0], ctx.goal[1], zg],
    );
    let mut a = DMatrix::<f64>::zeros(n, m);
    let mut b = vec![DVector::<f64>::zeros(n); dims];
    for (i, u) in params.enumerate() {
        let s = total * u;
        let q = at_length(polyline, &cum, s);
        let mut rhs = [q[0], q[1], 0.0];
        if let Some(d) = depths {
            rhs[2] = depth_at_length(d, &cum, s);
        }
        let f = table.first[i] as usize;
        for j in 0..k {
            let w = table.weights[i * k + j];
            let idx = f + j;
            if idx == 0 || idx == m + 1 {
                let fixed = if idx == 0 { start } else { goal };
                for c in 0..dims {
                    rhs[c] -= w * fixed[c];
                }
            } else {
                a[(i, idx - 1)] += w;
            }
        }
        for c in 0..dims {
            b[c][i] = rhs[c];
        }
    }
    let p = least_squares(&a, &b);
    (0..m)
        .flat_map(|j| p.iter().map(move |col| col[j]))
        .collect()
}

/// The depth at arc length `s` of a polyline whose cumulative lengths are `cum`.
fn depth_at_length(depths: &[f64], cum: &[f64], s: f64) -> f64 {
    let i = cum.partition_point(|&c| c <= s).clamp(1, depths.len() - 1);
    let l = cum[i] - cum[i - 1];
    let f = if l > 0.0 { (s - cum[i - 1]) / l } else { 0.0 };
    depths[i - 1] + f * (depths[i] - depths[i - 1])
}

/// The least-squares solution of `a p = b` for each coordinate's right-hand side in `b`.
/// The normal equations' Cholesky factor when `a` has full column rank (every spline family
/// with more samples than control points); otherwise, as for a family whose knots leave
/// some control point without a sample, the minimum-norm solution by SVD, so a degenerate
/// family still gets a fit instead of a panic.
fn least_squares(a: &DMatrix<f64>, b: &[DVector<f64>]) -> Vec<DVector<f64>> {
    let at = a.transpose();
    if let Some(chol) = (&at * a).cholesky() {
        return b.iter().map(|b| chol.solve(&(&at * b))).collect();
    }
    let svd = a.clone().svd(true, true);
    b.iter()
        .map(|b| {
            svd.solve(b, 1e-12)
                .unwrap_or_else(|_| DVector::zeros(a.ncols()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_and_subdivide_keep_the_shape() {
        let pts = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]];
        assert_eq!(resample(&pts, 4), vec![2.0, 0.0, 4.0, 0.0, 4.0, 2.0]);
        let w = subdivide([0.0, 0.0], &[4.0, 0.0], [4.0, 4.0]);
        assert_eq!(w, vec![2.0, 0.0, 4.0, 0.0, 4.0, 2.0]);
    }

    #[test]
    fn resample_and_subdivide_keep_the_shape_in_3d() {
        let pts = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [4.0, 0.0, 4.0]];
        let w = resample(&pts, 4);
        assert_eq!(w, vec![2.0, 0.0, 0.0, 4.0, 0.0, 0.0, 4.0, 0.0, 2.0]);
        let w = subdivide([0.0; 3], &[4.0, 0.0, 0.0], [4.0, 0.0, 4.0]);
        assert_eq!(w, vec![2.0, 0.0, 0.0, 4.0, 0.0, 0.0, 4.0, 0.0, 2.0]);
    }

    #[test]
    fn the_spline_fit_reproduces_a_path_of_its_own_family() {
        // A straight S -> D line is in every family: the fit must return points on it.
        let s = crate::testkit::open_scenario(12);
        let ctx = Context::new(&s);
        let fit = fit_spline(&ctx, &[s.start, s.goal], None);
        let (dx, dy) = (s.goal[0] - s.start[0], s.goal[1] - s.start[1]);
        let mut along = Vec::new();
        for p in fit.chunks(2) {
            let (px, py) = (p[0] - s.start[0], p[1] - s.start[1]);
            let off = (px * dy - py * dx) / dx.hypot(dy);
            assert!(off.abs() < 1e-9, "{p:?} is {off} cells off the line");
            along.push((px * dx + py * dy) / (dx * dx + dy * dy));
        }
        // In order from S to D, strictly inside.
        assert!(along.windows(2).all(|w| w[0] < w[1]), "{along:?}");
        assert!(along[0] > 0.0 && along[along.len() - 1] < 1.0);
    }

    #[test]
    fn a_rank_deficient_family_still_gets_a_fit() {
        // 12 control points sampled at only 2 internal knots: the basis cannot have full
        // column rank; the fit must still return finite points (MODEL.md §13 allows it).
        let mut s = crate::testkit::open_scenario(12);
        s.path.knots = 2;
        let ctx = Context::new(&s);
        let fit = fit_spline(&ctx, &[s.start, [30.0, 10.0], s.goal], None);
        assert_eq!(fit.len(), 24);
        assert!(fit.iter().all(|x| x.is_finite()), "{fit:?}");
    }
}
