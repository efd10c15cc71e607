//! Segment windows: how many of a path's segments one dispatch may walk.
//!
//! lavapipe (Mesa's llvmpipe, the software Vulkan driver CI and GPU-less machines run the
//! shader on) ends every loop of a shader invocation for good once that invocation has run
//! `LP_MAX_TGSI_LOOP_ITERATIONS` = 65,535 loop iterations in all, every loop counted
//! together (`gallivm/lp_bld_limits.h`: "shared between every loop"). Nothing reports it:
//! the walk simply stops, and a path comes back with the time of its first few hundred
//! segments or a flag from a half-done bisection. A per-path walk of a time-varying grid
//! (`evaluate_walk`: 1,153 segments, each with a spline sum, two grid lookups of three
//! bisections each) runs about 60 iterations a segment and passed the limit near segment
//! 1,050 on the double gyre; a 50-vortex field adds 51 a segment.
//!
//! So a generation runs as consecutive dispatches over windows of segments, each path's
//! running travel time and flags carried between them in its result (the arithmetic is the
//! same with one window or many, so results do not change). A window holds as many segments
//! as keep an invocation below a quarter of the limit by the bounds below, counted
//! generously (every loop's exit test as one more iteration). A hardware GPU has no such
//! limit; it runs the same windows, which cost it a few microseconds per dispatch.

use super::layout::{self, Params, WORKGROUP_SIZE};

/// lavapipe's limit on one invocation's loop iterations, all loops together.
pub const LAVAPIPE_LOOP_LIMIT: u64 = 65_535;

/// What a window may spend of it.
const WINDOW_BUDGET: u64 = LAVAPIPE_LOOP_LIMIT / 4;

/// What the loops of one lookup may run beyond what `Params` counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopCounts {
    /// A curvilinear grid's most quadrilaterals in one bucket (0 on a rectilinear grid).
    pub max_bucket: u32,
    /// The most terms one point's vortex sum runs: every vortex, or on a tiled field a
    /// tile's series terms plus its near vortices where that is more.
    pub vortex_terms: u32,
}

/// Iterations of a bisection over `n` sorted values (`grid_locate`), exit test included.
fn bisection(n: u32) -> u64 {
    u64::from(32 - n.leading_zeros()) + 2
}

/// Iterations of one grid lookup at one level (`grid_cell` then `grid_values`): the cell
/// (two bisections, or a curvilinear bucket's quadrilaterals, each one iteration and the
/// inverse map's loop over two roots with its exit test) and the frame (a bisection and the
/// two-frame blend).
fn lookup(p: &Params, max_bucket: u32) -> u64 {
    let cell = if p.grid_curvi == 1 {
        (u64::from(max_bucket) + 1) * 4
    } else {
        bisection(p.grid_nx) + bisection(p.grid_ny)
    };
    cell + time_lookup(p)
}

/// The frame bisection and the two-frame blend of `grid_values`.
fn time_lookup(p: &Params) -> u64 {
    bisection(p.grid_frames) + 3
}

/// An upper bound on the loop iterations one segment of one path costs an invocation, in
/// either entry point's per-segment work (the tiled walk's extra work is `tile_bound`'s).
pub fn segment_bound(p: &Params, l: LoopCounts) -> u64 {
    let spline = u64::from(p.degree) + 3;
    // The vortex sum: a tile's two loops (or the direct one), exit tests included.
    let vortices = u64::from(l.vortex_terms) + 2;
    let mut n = 1 + 2 * spline + vortices + u64::from(p.n_obstacles) + 1;
    if p.grid_mode != layout::GRID_NONE {
        let one = lookup(p, l.max_bucket);
        // `over_land`, a steady grid in `current_at`, or the walk's two lookups.
        n += 2 * one;
        if p.grid_levels > 0 {
            // Per lookup: the level bracket's scan, and a second level's frames.
            n += 2 * (u64::from(p.grid_levels) + 1 + time_lookup(p));
        }
    }
    n
}

/// An upper bound on one tile's loop iterations in `evaluate` (a workgroup per path): its
/// own segment, the scan, and for the tiled walk of a time-varying grid the walk of the
/// whole tile by invocation 0.
fn tile_bound(p: &Params, l: LoopCounts) -> u64 {
    let seg = segment_bound(p, l);
    let scan = u64::from(WORKGROUP_SIZE.trailing_zeros()) + 2;
    let walk = if p.grid_mode == layout::GRID_UNSTEADY {
        u64::from(WORKGROUP_SIZE) * seg + 2
    } else {
        0
    };
    1 + seg + scan + walk
}

/// Consecutive `[begin, end)` ranges covering `0..n` in steps of `step` (at least 1).
fn split(n: u32, step: u64) -> Vec<[u32; 2]> {
    let step = step.clamp(1, u64::from(u32::MAX)) as u32;
    let mut out = Vec::new();
    let mut begin = 0;
    while begin < n {
        let end = begin.saturating_add(step).min(n);
        out.push([begin, end]);
        begin = end;
    }
    if out.is_empty() {
        out.push([0, 0]);
    }
    out
}

/// The windows of `evaluate_walk`: as many segments each as fit the budget.
pub fn walk_windows(p: &Params, l: LoopCounts) -> Vec<[u32; 2]> {
    split(p.n_segments, WINDOW_BUDGET / segment_bound(p, l))
}

/// The windows of `evaluate`: whole tiles of [`WORKGROUP_SIZE`] segments, as many as fit.
pub fn tile_windows(p: &Params, l: LoopCounts) -> Vec<[u32; 2]> {
    let tiles = (WINDOW_BUDGET / tile_bound(p, l)).max(1);
    split(p.n_segments, tiles * u64::from(WORKGROUP_SIZE))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::context::Context;
    use crate::evaluation::gpu::pack::pack;
    use crate::testkit::bundled;

    #[test]
    fn windows_cover_every_segment_once_in_order() {
        for (n, step) in [(1153, 600), (1153, 1153), (1153, 5000), (7, 1), (0, 10)] {
            let w = split(n, step);
            assert_eq!(w[0][0], 0);
            assert_eq!(w.last().unwrap()[1], n);
            assert!(
                w.windows(2)
                    .all(|p| p[0][1] == p[1][0] && p[0][0] < p[0][1])
            );
        }
    }

    #[test]
    fn the_paper_runs_in_one_window_and_the_double_gyre_walk_in_several() {
        let s = bundled("paper-fixed");
        let p = pack(&s.current, &Context::new(&s));
        assert_eq!(tile_windows(&p.params, p.loops), vec![[0, 1153]]);
        let g = bundled("double-gyre");
        let p = pack(&g.current, &Context::new(&g));
        let w = walk_windows(&p.params, p.loops);
        assert!(w.len() >= 3, "{w:?}");
        // Each window stays far below lavapipe's limit by the bound.
        let per = segment_bound(&p.params, p.loops);
        assert!(
            w.iter()
                .all(|r| u64::from(r[1] - r[0]) * per <= LAVAPIPE_LOOP_LIMIT / 4)
        );
        // The tiled walk: one tile of 256 segments per window at most.
        assert!(
            tile_windows(&p.params, p.loops)
                .iter()
                .all(|r| r[1] - r[0] <= WORKGROUP_SIZE)
        );
    }
}
