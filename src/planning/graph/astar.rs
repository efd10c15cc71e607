//! The graph baseline's A* loop, once for the plane's lattice ([`super::lattice`]) and the
//! 3-D layers ([`super::layers`]): each says through [`Network`] what a node is, where its
//! edges lead, how an edge is timed and cleared of obstacles, and how far D is; the loop
//! (the heap, the relaxation, the lazy edge times of a time-varying field, the moving
//! obstacles' test, the straight edge to D) is written here alone.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::model::scenario::MovingDisc;

/// A lattice the search walks: nodes `0..nodes()`, each with `slots()` edge slots; the
/// search adds one node, `nodes()`, for D.
pub(super) trait Network {
    /// A node's place (and depth, on the layers).
    type End: Copy;
    /// Reused buffers for one edge's timing.
    type Buf: Default;

    fn nodes(&self) -> usize;
    fn slots(&self) -> usize;
    fn end(&self, node: usize) -> Self::End;
    /// Where slot `slot` of `node` leads and the edge's length (cells), if it is an edge.
    fn edge(&self, node: usize, slot: usize) -> Option<(usize, f64)>;
    /// The pieces an edge of `len` cells is timed in.
    fn pieces(&self, len: f64) -> usize;
    /// An admissible bound on the time from `a` to D, s.
    fn heuristic(&self, a: Self::End) -> f64;
    /// The straight edge `a -> b` from departure `t0`, in `cum.len()` pieces: each piece's
    /// end time (from `t0`) into `cum`, the total, or `None` where a piece cannot be flown.
    fn time_edge(
        &self,
        a: Self::End,
        b: Self::End,
        t0: f64,
        buf: &mut Self::Buf,
        cum: &mut [f64],
    ) -> Option<f64>;
    /// Whether the piece ends of `a -> b` stay clear of `discs`, entered at `t0`.
    fn clear(
        &self,
        discs: &[&MovingDisc],
        a: Self::End,
        b: Self::End,
        t0: f64,
        cum: &[f64],
    ) -> bool;
    /// Whether disc `d` could touch an edge of `len` cells from `a` taken at `t0` for `te`.
    fn may_meet(&self, d: &MovingDisc, a: Self::End, t0: f64, te: f64, len: f64) -> bool;
    /// D's distance from `a` (cells) where a straight edge joins them, else `None`.
    fn to_goal(&self, a: Self::End) -> Option<f64>;
}

/// What the search leaves: the best time to every node (D last), each node's parent
/// (`usize::MAX` for the source and the unreached), and how many nodes it expanded.
pub(super) struct Searched {
    pub best: Vec<f64>,
    pub parent: Vec<usize>,
    pub expanded: usize,
}

/// A* from node `source` (at `start`) to D (`goal`, node `net.nodes()`). `edge_t` holds
/// every edge's time where the field is steady (infinite where a static obstacle blocks
/// it), or NaN for each to be timed when relaxed (`lazy`); `fixed` and `moving` are the
/// static and the moving obstacles.
#[allow(clippy::too_many_arguments)]
pub(super) fn search<N: Network>(
    net: &N,
    source: usize,
    start: N::End,
    goal: N::End,
    lazy: bool,
    edge_t: &mut [f64],
    fixed: &[&MovingDisc],
    moving: &[&MovingDisc],
) -> Searched {
    let (nodes, slots) = (net.nodes(), net.slots());
    let goal_id = nodes;
    let mut best = vec![f64::INFINITY; nodes + 1];
    let mut parent = vec![usize::MAX; nodes + 1];
    let mut done = vec![false; nodes + 1];
    let mut heap = BinaryHeap::new();
    best[source] = 0.0;
    heap.push(Entry {
        key: net.heuristic(start),
        node: source,
    });
    let mut buf = N::Buf::default();
    let mut cum = vec![0.0; 64];
    let mut expanded = 0;
    while let Some(Entry { node, .. }) = heap.pop() {
        if done[node] {
            continue;
        }
        done[node] = true;
        expanded += 1;
        if node == goal_id {
            break;
        }
        let a = net.end(node);
        let t0 = best[node];
        let mut relax =
            |to: usize, b: N::End, te: f64, cum: &[f64], heap: &mut BinaryHeap<Entry>| {
                if !moving.is_empty() && !net.clear(moving, a, b, t0, cum) {
                    return;
                }
                let t = t0 + te;
                if t < best[to] {
                    best[to] = t;
                    parent[to] = node;
                    heap.push(Entry {
                        key: t + net.heuristic(b),
                        node: to,
                    });
                }
            };
        for slot in 0..slots {
            let at = node * slots + slot;
            // A precomputed infinite time is a blocked edge: skip it before looking further.
            if !lazy && !edge_t[at].is_finite() {
                continue;
            }
            let Some((to, len)) = net.edge(node, slot) else {
                continue;
            };
            if done[to] {
                continue;
            }
            let b = net.end(to);
            cum.resize(net.pieces(len), 0.0);
            if lazy {
                edge_t[at] = f64::INFINITY;
                if let Some(te) = net.time_edge(a, b, t0, &mut buf, &mut cum)
                    && net.clear(fixed, a, b, t0, &cum)
                {
                    edge_t[at] = te;
                    relax(to, b, te, &cum, &mut heap);
                }
                continue;
            }
            let te = edge_t[at];
            if !moving.iter().any(|d| net.may_meet(d, a, t0, te, len)) {
                relax(to, b, te, &[], &mut heap);
            } else {
                net.time_edge(a, b, t0, &mut buf, &mut cum);
                relax(to, b, te, &cum, &mut heap);
            }
        }
        if let Some(dg) = net.to_goal(a) {
            cum.resize(net.pieces(dg), 0.0);
            if let Some(te) = net.time_edge(a, goal, t0, &mut buf, &mut cum)
                && net.clear(fixed, a, goal, t0, &cum)
            {
                relax(goal_id, goal, te, &cum, &mut heap);
            }
        }
    }
    Searched {
        best,
        parent,
        expanded,
    }
}

/// A heap entry ordered by smallest key first.
#[derive(PartialEq)]
struct Entry {
    key: f64,
    node: usize,
}
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.key.total_cmp(&self.key).then(o.node.cmp(&self.node))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
