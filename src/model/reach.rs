//! How far a planner's path can reach: the open scheme's reach beyond the goal's distance,
//! and the bound on a path's ground length it gives (MODEL.md §17's frames "to a bound on
//! the arrival"). A leaf: `schemes` bounds its genes by it, `scenario` reads a forecast's
//! frames to it, and neither needs the other for it.

/// How far beyond `l` the open scheme's control points may lie, in units of `l`.
pub const OPEN_REACH: f64 = 1.5;

/// A bound on the ground length of any path the planners time with `m` control points,
/// metres. A B-spline is no longer than its control polygon `S, P_1 .. P_m, D`, and its
/// knots' chords no longer than it; every scheme keeps `P_j` within `OPEN_REACH l` of S
/// (`schemes.rs`), and `l`, S to D, is at most the domain's diagonal, so the polygon is at
/// most `R + 2 R (m - 1) + R + l` with `R = OPEN_REACH l`; `diagonal_m` is the domain's.
pub fn arrival_bound_m(m: usize, diagonal_m: f64) -> f64 {
    let reach = OPEN_REACH * diagonal_m;
    2.0 * reach * m as f64 + diagonal_m
}
