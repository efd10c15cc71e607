//! Shortest-time search over a square lattice (the paper's reference \[8\]: A* through a
//! current field), with obstacles tested at each edge's own arrival time.
//!
//! In a steady current an edge's travel time does not depend on when it is taken, so every
//! edge time is computed once, in parallel, before the search. In a time-varying current
//! (MODEL.md §15) each edge is timed when it is relaxed, from the label's departure time,
//! its pieces taking the current at their own start times; label-setting stays exact as long
//! as the network is FIFO (leaving later never arrives earlier), which holds where the
//! current changes slowly against the vehicle's speed, as ocean currents do. Static obstacles are
//! folded into those times (a blocked edge is never relaxed); moving or growing ones are
//! tested during the search at the times the vehicle would pass, which makes it a
//! time-dependent search. Edge times are constant, so the network is FIFO and label-setting
//! is exact for obstacles that only grow. For a moving obstacle, arriving earlier at a node
//! is not always better without waiting (a later arrival might let it pass); the search does
//! not wait or explore later arrivals, so there it finds the earliest-arrival path that never
//! meets an obstacle, which the refinement then improves.
//!
//! Every node lies in the closed domain, which is convex, so no edge leaves it; an edge is
//! skipped when one of its pieces cannot make headway (MODEL.md §4) or has its midpoint over
//! land (the current is NaN there, MODEL.md §15), or one of its piece ends
//! lies in an obstacle's disc at that point's arrival time.

use std::ops::ControlFlow;

use rayon::prelude::*;

use super::astar;
use crate::evaluation::context::Context;
use crate::evaluation::cpu::{Pieces, walk};
use crate::model::scenario::Domain;
use crate::model::scenario::MovingDisc;

/// Longest straight piece (cells) an edge is split into for its current samples: an eighth
/// of the paper's vortex radius, so the current along an edge is followed closely.
pub const EDGE_STEP_CELLS: f64 = 0.25;

/// Which lattice moves a node has (8, 16 or 32 neighbours).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Neighbourhood {
    N8,
    N16,
    N32,
}

impl Neighbourhood {
    pub fn from_count(n: usize) -> Option<Neighbourhood> {
        match n {
            8 => Some(Neighbourhood::N8),
            16 => Some(Neighbourhood::N16),
            32 => Some(Neighbourhood::N32),
            _ => None,
        }
    }

    pub fn count(self) -> usize {
        self.offsets().len()
    }

    /// The moves `(di, dj)` in lattice steps: the 8 king moves, then knight moves (16), then
    /// the (1, 3) and (2, 3) families (32); every one a primitive direction.
    pub fn offsets(self) -> Vec<(i32, i32)> {
        let mut base = vec![(1, 0), (1, 1)];
        if self != Neighbourhood::N8 {
            base.push((2, 1));
        }
        if self == Neighbourhood::N32 {
            base.extend([(3, 1), (3, 2)]);
        }
        let mut out = Vec::new();
        for &(a, b) in &base {
            for (x, y) in [(a, b), (b, a)] {
                for (sx, sy) in [(1, 1), (-1, 1), (1, -1), (-1, -1)] {
                    let o = (sx * x, sy * y);
                    if !out.contains(&o) {
                        out.push(o);
                    }
                }
            }
        }
        out
    }

    /// The worst ratio of a lattice path's length to the straight distance in free space,
    /// `1 / cos(gap / 2)` for the widest angle between adjacent moves: a straight line is
    /// followed by the two moves that bracket it.
    pub fn length_bound(self) -> f64 {
        let mut angles: Vec<f64> = self
            .offsets()
            .iter()
            .map(|&(x, y)| (y as f64).atan2(x as f64))
            .collect();
        angles.sort_by(f64::total_cmp);
        let mut gap: f64 = 0.0;
        for w in angles.windows(2) {
            gap = gap.max(w[1] - w[0]);
        }
        gap = gap.max(angles[0] + std::f64::consts::TAU - angles[angles.len() - 1]);
        1.0 / (gap / 2.0).cos()
    }
}

/// The lattice: nodes `start + spacing * (i, j)` inside the domain, so S is a node.
#[derive(Debug, Clone)]
pub struct Lattice {
    pub spacing: f64,
    /// Coordinates of node column 0 / row 0, cells.
    pub origin: [f64; 2],
    pub nx: usize,
    pub ny: usize,
    pub offsets: Vec<(i32, i32)>,
}

impl Lattice {
    pub fn new(domain: &Domain, start: [f64; 2], spacing: f64, nb: Neighbourhood) -> Lattice {
        let lo = |s: f64| (s / spacing + 1e-9).floor();
        let (i0, j0) = (lo(start[0]), lo(start[1]));
        let (i1, j1) = (lo(domain.width - start[0]), lo(domain.height - start[1]));
        Lattice {
            spacing,
            origin: [start[0] - i0 * spacing, start[1] - j0 * spacing],
            nx: (i0 + i1) as usize + 1,
            ny: (j0 + j1) as usize + 1,
            offsets: nb.offsets(),
        }
    }

    pub fn nodes(&self) -> usize {
        self.nx * self.ny
    }

    pub fn point(&self, node: usize) -> [f64; 2] {
        let (i, j) = (node % self.nx, node / self.nx);
        [
            (self.origin[0] + i as f64 * self.spacing),
            (self.origin[1] + j as f64 * self.spacing),
        ]
    }

    /// The node `k`-th neighbour of `node` leads to, if it is on the lattice.
    pub(super) fn neighbour(&self, node: usize, k: usize) -> Option<usize> {
        let (i, j) = ((node % self.nx) as i64, (node / self.nx) as i64);
        let (di, dj) = self.offsets[k];
        let (a, b) = (i + di as i64, j + dj as i64);
        (a >= 0 && b >= 0 && (a as usize) < self.nx && (b as usize) < self.ny)
            .then(|| b as usize * self.nx + a as usize)
    }

    /// The node nearest to `p` (clamped to the lattice).
    pub fn nearest(&self, p: [f64; 2]) -> usize {
        let f = |v: f64, o: f64, n: usize| {
            (((v - o) / self.spacing).round().max(0.0) as usize).min(n - 1)
        };
        f(p[1], self.origin[1], self.ny) * self.nx + f(p[0], self.origin[0], self.nx)
    }
}

/// Edge timing and obstacle tests, in the evaluator's units (cells, m/s, cells/s).
struct Edges<'a>(&'a Context);

impl Edges<'_> {
    /// Times a straight edge `a -> b` split into `n` equal pieces, each timed by MODEL.md §4
    /// with the current at its midpoint; writes the cumulative time at each piece's end into
    /// `cum` (length `n`) and returns the total, or `None` when a piece is infeasible.
    /// `t0` is the departure time; a steady field ignores it.
    fn time_edge(
        &self,
        a: [f64; 2],
        b: [f64; 2],
        n: usize,
        buf: &mut EdgeBuf,
        cum: &mut [f64],
        t0: f64,
    ) -> Option<f64> {
        buf.fill(a, b, n);
        let (dx, dy) = ((b[0] - a[0]) / n as f64, (b[1] - a[1]) / n as f64);
        let pieces = Pieces::first(n, &buf.mx, &buf.my, &mut buf.cu, &mut buf.cv);
        walk(
            self.0,
            pieces,
            t0,
            0.0,
            |_| ([dx, dy], 0.0),
            |i, t, dt| {
                cum[i] = t + dt;
                ControlFlow::Continue(())
            },
        )
        .ok()
    }

    /// Whether the points of edge `a -> b` (its piece ends, the start excluded) stay clear of
    /// `discs` when the edge is entered at `t0` and its pieces end at `t0 + cum[i]`.
    fn clear(discs: &[&MovingDisc], a: [f64; 2], b: [f64; 2], t0: f64, cum: &[f64]) -> bool {
        let n = cum.len();
        for (i, &tc) in cum.iter().enumerate() {
            let f = (i + 1) as f64 / n as f64;
            let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
            for d in discs {
                let (c, r) = d.at(t0 + tc);
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                if dx * dx + dy * dy <= r * r {
                    return false;
                }
            }
        }
        true
    }
}

/// Reused buffers for one edge's current samples.
#[derive(Default)]
struct EdgeBuf {
    mx: Vec<f64>,
    my: Vec<f64>,
    cu: Vec<f64>,
    cv: Vec<f64>,
}

impl EdgeBuf {
    fn fill(&mut self, a: [f64; 2], b: [f64; 2], n: usize) {
        for v in [&mut self.mx, &mut self.my, &mut self.cu, &mut self.cv] {
            if v.len() < n {
                v.resize(n, 0.0);
            }
        }
        for i in 0..n {
            let f = (i as f64 + 0.5) / n as f64;
            self.mx[i] = a[0] + f * (b[0] - a[0]);
            self.my[i] = a[1] + f * (b[1] - a[1]);
        }
    }
}

/// Whether disc `d` could touch an edge of `len` cells from `p` taken from `t0` for `te`
/// seconds: its centre moves at most `|v| te`, its radius grows by at most `growth te`.
/// When it cannot, the edge's pieces need no timing for the test.
pub(super) fn may_meet(d: &MovingDisc, p: [f64; 2], t0: f64, te: f64, len: f64) -> bool {
    let (c, r) = d.at(t0);
    let reach = r + d.edge_speed() * te + len;
    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
    dx * dx + dy * dy <= reach * reach
}

/// Pieces an edge of `len` cells is split into.
pub(super) fn pieces(len: f64) -> usize {
    ((len / EDGE_STEP_CELLS).ceil() as usize).max(2)
}

/// Every edge's time in a steady field, in parallel; static obstacles make it infinite.
fn precompute(
    lattice: &Lattice,
    edges: &Edges<'_>,
    lens: &[f64],
    fixed: &[&MovingDisc],
    edge_t: &mut [f64],
) {
    let k = lattice.offsets.len();
    edge_t.par_chunks_mut(k * 64).enumerate().for_each_init(
        || (EdgeBuf::default(), vec![0.0; 16]),
        |(buf, cum), (chunk, out)| {
            for (r, t) in out.iter_mut().enumerate() {
                let (node, e) = ((chunk * k * 64 + r) / k, r % k);
                let Some(to) = lattice.neighbour(node, e) else {
                    continue;
                };
                let (a, b) = (lattice.point(node), lattice.point(to));
                let n = pieces(lens[e]);
                cum.resize(n, 0.0);
                if let Some(te) = edges.time_edge(a, b, n, buf, cum, 0.0)
                    && Edges::clear(fixed, a, b, 0.0, cum)
                {
                    *t = te;
                }
            }
        },
    );
}

/// What the search found.
#[derive(Debug, Clone)]
pub struct LatticePath {
    /// S, lattice nodes, D (cells).
    pub points: Vec<[f64; 2]>,
    /// Each point's depth, metres, on the 3-D lattice ([`super::layers`]); `None` in 2-D.
    pub depths_m: Option<Vec<f64>>,
    /// Arrival time at each point, s.
    pub times_s: Vec<f64>,
    /// Nodes taken off the queue.
    pub expanded: usize,
    pub nodes: usize,
    pub edges: usize,
}

/// The length of each of the lattice's moves (cells), and how far the longest reaches (a
/// hair over it): D is joined from every node within it.
pub(super) fn move_lengths(lattice: &Lattice) -> (Vec<f64>, f64) {
    let h = lattice.spacing;
    let lens: Vec<f64> = lattice
        .offsets
        .iter()
        .map(|&(a, b)| h * ((a * a + b * b) as f64).sqrt())
        .collect();
    let reach = lens.iter().cloned().fold(0.0, f64::max) * (1.0 + 1e-9);
    (lens, reach)
}

/// The path the search found, S to D (`goal_id` standing for D, off the lattice): its
/// points, S and D exactly, and its arrival times.
fn traced(
    lattice: &Lattice,
    parent: &[usize],
    best: &[f64],
    goal_id: usize,
    [start, goal]: [[f64; 2]; 2],
) -> (Vec<[f64; 2]>, Vec<f64>) {
    let chain = chain(parent, goal_id);
    let mut points: Vec<[f64; 2]> = chain
        .iter()
        .map(|&n| if n == goal_id { goal } else { lattice.point(n) })
        .collect();
    points[0] = start;
    (points, chain.iter().map(|&n| best[n]).collect())
}

/// A* from S to D (the context's start and goal). `speed_bound_mps` bounds the current's speed everywhere, so
/// `distance / (V + bound)` never overestimates the time left (admissible); D is joined by a
/// straight edge from every node within one move of it, so it need not lie on the lattice.
/// Returns `None` when D cannot be reached.
pub fn search(lattice: &Lattice, ctx: &Context, speed_bound_mps: f64) -> Option<LatticePath> {
    let (start, goal) = (ctx.start, ctx.goal);
    let edges = Edges(ctx);
    let k = lattice.offsets.len();
    let nodes = lattice.nodes();
    let (lens, reach) = move_lengths(lattice);
    let (fixed, moving): (Vec<&MovingDisc>, Vec<&MovingDisc>) =
        ctx.discs.iter().partition(|d| !d.is_dynamic());

    // Every edge's time, once, in parallel; static obstacles make it infinite. A time-varying
    // field has no fixed edge times: each is timed when relaxed (`lazy`).
    let lazy = !ctx.field.is_steady();
    let mut edge_t = vec![if lazy { f64::NAN } else { f64::INFINITY }; nodes * k];
    if !lazy {
        precompute(lattice, &edges, &lens, &fixed, &mut edge_t);
    }
    let plane = Plane {
        lattice,
        edges,
        lens,
        reach,
        goal,
        cell: ctx.domain.cell_size_m,
        speed_mps: ctx.speed_mps,
        speed_bound_mps,
    };
    let s = lattice.nearest(start);
    let found = astar::search(&plane, s, start, goal, lazy, &mut edge_t, &fixed, &moving);
    let goal_id = nodes;
    if !found.best[goal_id].is_finite() {
        return None;
    }
    let (points, times_s) = traced(lattice, &found.parent, &found.best, goal_id, [start, goal]);
    Some(LatticePath {
        times_s,
        points,
        depths_m: None,
        expanded: found.expanded,
        nodes,
        edges: edge_t.iter().filter(|t| t.is_finite()).count(),
    })
}

/// The plane's lattice as the A* loop walks it: node `n` at `lattice.point(n)`, slot `e`
/// the move `lattice.offsets[e]`.
struct Plane<'a> {
    lattice: &'a Lattice,
    edges: Edges<'a>,
    lens: Vec<f64>,
    /// The longest move: D is joined from every node within it.
    reach: f64,
    goal: [f64; 2],
    cell: f64,
    speed_mps: f64,
    speed_bound_mps: f64,
}

impl Plane<'_> {
    fn to_goal_cells(&self, p: [f64; 2]) -> f64 {
        ((self.goal[0] - p[0]).powi(2) + (self.goal[1] - p[1]).powi(2)).sqrt()
    }
}

impl astar::Network for Plane<'_> {
    type End = [f64; 2];
    type Buf = EdgeBuf;

    fn nodes(&self) -> usize {
        self.lattice.nodes()
    }

    fn slots(&self) -> usize {
        self.lattice.offsets.len()
    }

    fn end(&self, node: usize) -> [f64; 2] {
        self.lattice.point(node)
    }

    fn edge(&self, node: usize, slot: usize) -> Option<(usize, f64)> {
        let to = self.lattice.neighbour(node, slot)?;
        Some((to, self.lens[slot]))
    }

    fn pieces(&self, len: f64) -> usize {
        pieces(len)
    }

    /// `distance / (V + bound)`, which never overestimates the time left (admissible).
    fn heuristic(&self, p: [f64; 2]) -> f64 {
        self.to_goal_cells(p) * self.cell / (self.speed_mps + self.speed_bound_mps)
    }

    fn time_edge(
        &self,
        a: [f64; 2],
        b: [f64; 2],
        t0: f64,
        buf: &mut EdgeBuf,
        cum: &mut [f64],
    ) -> Option<f64> {
        self.edges.time_edge(a, b, cum.len(), buf, cum, t0)
    }

    fn clear(&self, discs: &[&MovingDisc], a: [f64; 2], b: [f64; 2], t0: f64, cum: &[f64]) -> bool {
        Edges::clear(discs, a, b, t0, cum)
    }

    fn may_meet(&self, d: &MovingDisc, a: [f64; 2], t0: f64, te: f64, len: f64) -> bool {
        may_meet(d, a, t0, te, len)
    }

    fn to_goal(&self, a: [f64; 2]) -> Option<f64> {
        let dg = self.to_goal_cells(a);
        (dg <= self.reach).then_some(dg)
    }
}

/// The nodes from the search's source to `goal`, following `parent` (`usize::MAX` at the
/// source).
pub(super) fn chain(parent: &[usize], goal: usize) -> Vec<usize> {
    let mut chain = vec![goal];
    while let Some(&last) = chain.last() {
        if parent[last] == usize::MAX {
            break;
        }
        chain.push(parent[last]);
    }
    chain.reverse();
    chain
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbourhoods_have_their_counts_and_bounds() {
        assert_eq!(Neighbourhood::N8.count(), 8);
        assert_eq!(Neighbourhood::N16.count(), 16);
        assert_eq!(Neighbourhood::N32.count(), 32);
        // 8: moves every 45 deg -> 1 / cos(22.5 deg).
        let b8 = 1.0 / (std::f64::consts::PI / 8.0).cos();
        assert!((Neighbourhood::N8.length_bound() - b8).abs() < 1e-12);
        // 16: widest gap between (1,0) and (2,1), atan(1/2) = 26.57 deg.
        let b16 = 1.0 / (0.5f64.atan() / 2.0).cos();
        assert!((Neighbourhood::N16.length_bound() - b16).abs() < 1e-12);
        // 32: widest gap between (1,0) and (3,1), atan(1/3).
        let b32 = 1.0 / ((1.0f64 / 3.0).atan() / 2.0).cos();
        assert!((Neighbourhood::N32.length_bound() - b32).abs() < 1e-12);
    }

    #[test]
    fn lattice_contains_start_and_stays_in_the_domain() {
        let d = Domain {
            width: 10.0,
            height: 7.0,
            cell_size_m: 1000.0,
        };
        let l = Lattice::new(&d, [1.25, 0.3], 0.5, Neighbourhood::N8);
        let s = l.nearest([1.25, 0.3]);
        assert_eq!(l.point(s), [1.25, 0.3]);
        for n in 0..l.nodes() {
            assert!(d.contains(l.point(n)), "{:?}", l.point(n));
        }
        assert_eq!(l.nx, 20);
        assert_eq!(l.ny, 14);
    }
}
