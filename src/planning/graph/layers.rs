//! The graph baseline's lattice in 3-D (MODEL.md §19): the square lattice of
//! [`super::lattice`] on each of a few depth layers, with an edge for every lattice move
//! from any layer to any layer the pitch limit lets the vehicle reach over the move's
//! horizontal length, so the lattice dives as steeply as the vehicle can. Each edge is timed
//! by the evaluator's own walk ([`crate::evaluation::cpu::walk_polyline`] with depths: §19's direction,
//! the decay, the z-level grid linear in depth), so land, the sea floor and a current too
//! strong block it as they block a path; its piece ends are tested against each obstacle at
//! the depths it spans. The search is [`super::lattice::search`]'s A*, steady edge times
//! precomputed in parallel, time-varying ones timed when relaxed.
//!
//! The layers are the model's own depth levels on a z-level grid (thinned evenly to at most
//! [`MAX_LAYERS`]), else [`PLAIN_LAYERS`] evenly spaced from the surface to the domain's
//! depth, with S's and D's depths added so both are nodes.

use std::ops::ControlFlow;

use rayon::prelude::*;

use super::astar;
use super::lattice::{Lattice, LatticePath, chain, may_meet, move_lengths};
use crate::evaluation::context::Context;
use crate::evaluation::cpu::depth::{current, too_steep};
use crate::evaluation::cpu::{PolylineBuf, piece_time, walk_polyline};
use crate::model::field::levels::Levels;
use crate::model::scenario::{Depth, MovingDisc};

/// Layers evenly spaced over the depth where the scenario has no z-level grid.
pub const PLAIN_LAYERS: usize = 11;

/// The most model levels taken as layers.
pub const MAX_LAYERS: usize = 16;

/// Longest straight piece (cells) an edge is split into: twice the plane's, since a 3-D
/// lattice has many more edges; the refinement follows the current closely after.
pub const EDGE_STEP_CELLS: f64 = 1.0;

/// The layers' depths, metres, ascending: the model's levels within the domain (at most
/// [`MAX_LAYERS`]) or [`PLAIN_LAYERS`] even ones, and S's and D's depths.
pub fn layer_depths(d: &Depth, levels: Option<&Levels>) -> Vec<f64> {
    let mut z: Vec<f64> = match levels {
        Some(l) => l
            .depths_m
            .iter()
            .copied()
            .filter(|&z| (0.0..=d.depth_m).contains(&z))
            .collect(),
        None => (0..PLAIN_LAYERS)
            .map(|i| d.depth_m * i as f64 / (PLAIN_LAYERS - 1) as f64)
            .collect(),
    };
    if z.len() > MAX_LAYERS {
        let n = z.len();
        z = (0..MAX_LAYERS)
            .map(|i| z[i * (n - 1) / (MAX_LAYERS - 1)])
            .collect();
    }
    z.extend([d.start_m, d.goal_m]);
    z.sort_by(f64::total_cmp);
    z.dedup();
    z
}

/// How many edge times a lattice of `plane_nodes` nodes per layer keeps.
pub fn edge_count(plane_nodes: usize, layers: usize, neighbours: usize) -> usize {
    plane_nodes * layers * neighbours * layers
}

fn pieces(len: f64) -> usize {
    ((len / EDGE_STEP_CELLS).ceil() as usize).max(2)
}

/// One end of an edge: its place (cells) and depth (m).
#[derive(Clone, Copy)]
struct End {
    p: [f64; 2],
    z: f64,
}

impl End {
    fn at(p: [f64; 2], z: f64) -> End {
        End { p, z }
    }
}

/// Reused buffers for one edge's piece ends, and for its walk.
#[derive(Default)]
struct EdgeBuf {
    points: Vec<[f64; 2]>,
    depths: Vec<f64>,
    walk: PolylineBuf,
}

/// Times the straight edge `a -> b` split into `n` equal pieces from departure time `t0`;
/// writes each piece's end time (from `t0`) into `cum` (length `n`) and returns the total,
/// `None` where a piece cannot be flown.
fn time_edge(
    ctx: &Context,
    a: End,
    b: End,
    t0: f64,
    buf: &mut EdgeBuf,
    cum: &mut [f64],
) -> Option<f64> {
    let n = cum.len();
    buf.points.clear();
    buf.depths.clear();
    for i in 0..=n {
        let f = i as f64 / n as f64;
        buf.points.push([
            a.p[0] + f * (b.p[0] - a.p[0]),
            a.p[1] + f * (b.p[1] - a.p[1]),
        ]);
        buf.depths.push(a.z + f * (b.z - a.z));
    }
    walk_polyline(
        ctx,
        &buf.points,
        Some(&buf.depths),
        None,
        &mut buf.walk,
        t0,
        0.0,
        |i, t, dt| {
            cum[i] = t + dt;
            ControlFlow::Continue(())
        },
    )
    .ok()
}

/// Whether the piece ends of `a -> b` (its start excluded) stay clear of `discs` at the
/// depths they span, entered at `t0` with piece ends at `t0 + cum[i]`.
fn clear(discs: &[&MovingDisc], a: End, b: End, t0: f64, cum: &[f64]) -> bool {
    let n = cum.len();
    for (i, &tc) in cum.iter().enumerate() {
        let f = (i + 1) as f64 / n as f64;
        let p = [
            a.p[0] + f * (b.p[0] - a.p[0]),
            a.p[1] + f * (b.p[1] - a.p[1]),
        ];
        let z = a.z + f * (b.z - a.z);
        for d in discs {
            if !d.spans(z) {
                continue;
            }
            let (c, r) = d.at(t0 + tc);
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            if dx * dx + dy * dy <= r * r {
                return false;
            }
        }
    }
    true
}

/// The lattice's nodes and edges: node `p * layers + layer` (a plane node's layers side by
/// side), edge slot `move * layers + to`.
struct Layered<'a> {
    plane: &'a Lattice,
    depths: &'a [f64],
    cell: f64,
    tan2: f64,
    lens: Vec<f64>,
}

impl Layered<'_> {
    fn nodes(&self) -> usize {
        self.plane.nodes() * self.depths.len()
    }

    fn slots(&self) -> usize {
        self.plane.offsets.len() * self.depths.len()
    }

    fn end(&self, node: usize) -> End {
        let nl = self.depths.len();
        End {
            p: self.plane.point(node / nl),
            z: self.depths[node % nl],
        }
    }

    /// Where slot `slot` of `node` leads and the move's length (cells), if it is on the
    /// lattice and not too steep.
    fn edge(&self, node: usize, slot: usize) -> Option<(usize, f64)> {
        let nl = self.depths.len();
        let (e, layer) = (slot / nl, slot % nl);
        let to = self.plane.neighbour(node / nl, e)? * nl + layer;
        self.pitch_ok(self.end(node), self.end(to))
            .then_some((to, self.lens[e]))
    }

    fn pitch_ok(&self, a: End, b: End) -> bool {
        !too_steep(
            b.p[0] - a.p[0],
            b.p[1] - a.p[1],
            b.z - a.z,
            self.cell,
            self.tan2,
        )
    }
}

/// Every edge's time in a steady field, in parallel, one plane node's edges (all its
/// layers) at a time: a move's pieces have the same midpoints in the plane whatever layers
/// it joins, so the analytic current there is computed once per move and only scaled by
/// each piece's decay, and the grid's part looked up at each piece's depth (MODEL.md §19,
/// as [`walk`] takes it in a steady field). Static obstacles make an edge infinite.
fn precompute(net: &Layered<'_>, ctx: &Context, fixed: &[&MovingDisc], edge_t: &mut [f64]) {
    let (nl, slots) = (net.depths.len(), net.slots());
    let (v2, cell) = (ctx.speed_mps * ctx.speed_mps, ctx.domain.cell_size_m);
    edge_t.par_chunks_mut(nl * slots).enumerate().for_each_init(
        || (Vec::new(), Vec::new(), Vec::new()),
        |(mids, analytic, cum): &mut (Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<f64>), (p, out)| {
            let a0 = net.plane.point(p);
            for e in 0..net.plane.offsets.len() {
                let Some(q) = net.plane.neighbour(p, e) else {
                    continue;
                };
                let b0 = net.plane.point(q);
                let n = pieces(net.lens[e]);
                let (dx, dy) = ((b0[0] - a0[0]) / n as f64, (b0[1] - a0[1]) / n as f64);
                mids.clear();
                analytic.clear();
                cum.resize(n, 0.0);
                for i in 0..n {
                    let f = (i as f64 + 0.5) / n as f64;
                    let m = [a0[0] + f * (b0[0] - a0[0]), a0[1] + f * (b0[1] - a0[1])];
                    mids.push(m);
                    analytic.push(ctx.field.velocity(0.0, m));
                }
                for la in 0..nl {
                    for lb in 0..nl {
                        let (a, b) = (
                            End {
                                p: a0,
                                z: net.depths[la],
                            },
                            End {
                                p: b0,
                                z: net.depths[lb],
                            },
                        );
                        if !net.pitch_ok(a, b) {
                            continue;
                        }
                        let dz = (b.z - a.z) / n as f64;
                        let mut t = 0.0;
                        let ok = (0..n).all(|i| {
                            let z = a.z + (i as f64 + 0.5) * dz;
                            let Some(c) = current(ctx, 0.0, mids[i], z, analytic[i]) else {
                                return false;
                            };
                            match piece_time([dx, dy], Some(dz), c, v2, cell) {
                                Some(dt) => {
                                    t += dt;
                                    cum[i] = t;
                                    true
                                }
                                None => false,
                            }
                        });
                        if ok && clear(fixed, a, b, 0.0, cum) {
                            out[la * slots + e * nl + lb] = t;
                        }
                    }
                }
            }
        },
    );
}

/// A* from S to D at their depths over the layered lattice; `speed_bound_mps` bounds the
/// current's speed everywhere, so `distance / (V + bound)` (3-D distance) never overestimates
/// the time left. D is joined by a straight edge from every node within one move of it
/// whose pitch allows. `None` when D cannot be reached (or the scenario is 2-D).
pub fn search(
    plane: &Lattice,
    depths: &[f64],
    ctx: &Context,
    speed_bound_mps: f64,
) -> Option<LatticePath> {
    let d = ctx.depth?;
    let cell = ctx.domain.cell_size_m;
    let (lens, reach) = move_lengths(plane);
    let net = Layered {
        plane,
        depths,
        cell,
        tan2: d.tan_pitch().powi(2),
        lens,
    };
    let (start, goal) = (End::at(ctx.start, d.start_m), End::at(ctx.goal, d.goal_m));
    let nodes = net.nodes();
    let (fixed, moving): (Vec<&MovingDisc>, Vec<&MovingDisc>) =
        ctx.discs.iter().partition(|d| !d.is_dynamic());
    let (lazy, mut edge_t) = edge_times(&net, ctx, &fixed);
    let s = {
        let layer = depths.iter().position(|&z| z == start.z)?;
        plane.nearest(start.p) * depths.len() + layer
    };
    let walked = Walked {
        net: &net,
        ctx,
        goal,
        reach,
        speed_sum: ctx.speed_mps + speed_bound_mps,
    };
    let found = astar::search(&walked, s, start, goal, lazy, &mut edge_t, &fixed, &moving);
    let goal_id = nodes;
    if !found.best[goal_id].is_finite() {
        return None;
    }
    let (points, depths_m, times_s) =
        traced(&net, &found.parent, &found.best, goal_id, [start, goal]);
    Some(LatticePath {
        times_s,
        points,
        depths_m: Some(depths_m),
        expanded: found.expanded,
        nodes,
        edges: edge_t.iter().filter(|t| t.is_finite()).count(),
    })
}

/// The layered lattice as the A* loop walks it, with what its edges are timed by.
struct Walked<'a> {
    net: &'a Layered<'a>,
    ctx: &'a Context,
    goal: End,
    /// The longest move in the plane: D is joined from every node within it.
    reach: f64,
    /// `V + bound`, m/s.
    speed_sum: f64,
}

impl astar::Network for Walked<'_> {
    type End = End;
    type Buf = EdgeBuf;

    fn nodes(&self) -> usize {
        self.net.nodes()
    }

    fn slots(&self) -> usize {
        self.net.slots()
    }

    fn end(&self, node: usize) -> End {
        self.net.end(node)
    }

    fn edge(&self, node: usize, slot: usize) -> Option<(usize, f64)> {
        self.net.edge(node, slot)
    }

    fn pieces(&self, len: f64) -> usize {
        pieces(len)
    }

    /// The 3-D distance over `V + bound`: never more than the time left (admissible).
    fn heuristic(&self, a: End) -> f64 {
        distance_m(a, self.goal, self.net.cell) / self.speed_sum
    }

    fn time_edge(
        &self,
        a: End,
        b: End,
        t0: f64,
        buf: &mut EdgeBuf,
        cum: &mut [f64],
    ) -> Option<f64> {
        time_edge(self.ctx, a, b, t0, buf, cum)
    }

    fn clear(&self, discs: &[&MovingDisc], a: End, b: End, t0: f64, cum: &[f64]) -> bool {
        clear(discs, a, b, t0, cum)
    }

    fn may_meet(&self, d: &MovingDisc, a: End, t0: f64, te: f64, len: f64) -> bool {
        may_meet(d, a.p, t0, te, len)
    }

    fn to_goal(&self, a: End) -> Option<f64> {
        let dg = (self.goal.p[0] - a.p[0]).hypot(self.goal.p[1] - a.p[1]);
        (dg <= self.reach && self.net.pitch_ok(a, self.goal)).then_some(dg)
    }
}

/// Every edge's time where the field is steady (static obstacles making it infinite), or
/// NaN for each to be timed when relaxed (`lazy`, the first value).
fn edge_times(net: &Layered, ctx: &Context, fixed: &[&MovingDisc]) -> (bool, Vec<f64>) {
    let lazy = !ctx.field.is_steady() || ctx.levels.as_deref().is_some_and(|l| !l.is_steady());
    let n = net.nodes() * net.slots();
    let mut edge_t = vec![if lazy { f64::NAN } else { f64::INFINITY }; n];
    if !lazy {
        precompute(net, ctx, fixed, &mut edge_t);
    }
    (lazy, edge_t)
}

/// The straight distance from `a` to `b`, metres (`cell` metres a cell).
fn distance_m(a: End, b: End, cell: f64) -> f64 {
    let (dx, dy) = ((b.p[0] - a.p[0]) * cell, (b.p[1] - a.p[1]) * cell);
    (dx * dx + dy * dy + (b.z - a.z).powi(2)).sqrt()
}

/// The path the search found, S to D (`goal_id` standing for D): its points (S exactly),
/// depths and arrival times.
fn traced(
    net: &Layered,
    parent: &[usize],
    best: &[f64],
    goal_id: usize,
    [start, goal]: [End; 2],
) -> (Vec<[f64; 2]>, Vec<f64>, Vec<f64>) {
    let chain = chain(parent, goal_id);
    let ends: Vec<End> = (chain.iter())
        .map(|&n| if n == goal_id { goal } else { net.end(n) })
        .collect();
    let mut points: Vec<[f64; 2]> = ends.iter().map(|e| e.p).collect();
    points[0] = start.p;
    let times = chain.iter().map(|&n| best[n]).collect();
    (points, ends.iter().map(|e| e.z).collect(), times)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation::cpu::depth::too_steep;
    use crate::model::scenario::Scenario;
    use crate::planning::graph::{GraphSettings, baseline};

    /// S (10, 10) at `zs`, D at `goal` and `zg`, 1000 m cells, V = 2 m/s, floor 500 m;
    /// `extra` TOML appended.
    fn deep(zs: f64, goal: [f64; 2], zg: f64, extra: &str) -> Scenario {
        let text = format!(
            "name = \"deep\"\n[domain]\nwidth = 100.0\nheight = 40.0\ndepth_m = 500.0\n\
             [vehicle]\nspeed_mps = 2.0\n{extra}\n[mission]\nstart = [10.0, 10.0]\n\
             goal = [{}, {}]\nstart_depth_m = {zs}\ngoal_depth_m = {zg}\n\
             [path]\ncontrol_points = 4\nknots = 100\n",
            goal[0], goal[1]
        );
        Scenario::from_toml(&text, std::path::Path::new("deep.toml")).unwrap()
    }

    fn settings() -> GraphSettings {
        GraphSettings {
            routes: false,
            ..GraphSettings::default()
        }
    }

    #[test]
    fn layers_are_the_model_levels_or_even_and_hold_s_and_d() {
        let s = deep(120.0, [60.0, 10.0], 0.0, "");
        let z = layer_depths(&s.depth.unwrap(), None);
        assert_eq!(z.len(), PLAIN_LAYERS + 1, "{z:?}");
        assert_eq!((z[0], z[z.len() - 1]), (0.0, 500.0));
        assert!(
            z.contains(&120.0) && z.windows(2).all(|w| w[0] < w[1]),
            "{z:?}"
        );
    }

    #[test]
    fn in_still_water_the_reference_is_the_straight_3d_line() {
        // MODEL.md §19: time = 3-D length / V. The line from 100 m to 300 m is on no
        // lattice (its layers are 50 m apart, its moves 2.5 km): the refinement finds it.
        let s = deep(100.0, [60.0, 10.0], 300.0, "");
        let b = baseline(&s, &settings()).unwrap();
        let want = 50_000f64.hypot(200.0) / 2.0;
        let lattice = b.lattice_time_s;
        assert!(
            lattice >= want && lattice < want * 1.01,
            "{lattice} vs {want}"
        );
        for (what, t) in [
            ("refined", b.refined_time_s()),
            ("spline", b.spline.cost_s()),
        ] {
            assert!(
                t >= want * (1.0 - 1e-12) && t < want * (1.0 + 1e-5),
                "{what}: {t} vs {want}"
            );
        }
        assert_eq!(b.reference().map(|r| r.layered), Some(true));
        // S's and D's depths are even layers already.
        assert_eq!(b.layers_m.as_ref().map(|z| z.len()), Some(PLAIN_LAYERS));
    }

    #[test]
    fn a_pitch_limit_makes_the_reference_climb_the_long_way() {
        // 400 m up over 2 km with a 5-degree limit cannot be flown straight: a path must
        // cover at least 400 m / tan(5 deg) = 4.57 km horizontally, and in still water the
        // least time is that length's 3-D length / V, at the limit all the way.
        let s = deep(400.0, [12.0, 10.0], 0.0, "max_pitch_deg = 5.0");
        let d = s.depth.unwrap();
        let h_min = 400.0 / d.tan_pitch();
        let bound = h_min.hypot(400.0) / 2.0;
        let b = baseline(&s, &settings()).unwrap();
        // Every lattice edge is within the limit.
        let (p, z) = (&b.lattice.points, b.lattice.depths_m.as_ref().unwrap());
        let tan2 = d.tan_pitch().powi(2);
        for i in 0..p.len() - 1 {
            let (dx, dy, dz) = (
                p[i + 1][0] - p[i][0],
                p[i + 1][1] - p[i][1],
                z[i + 1] - z[i],
            );
            assert!(!too_steep(dx, dy, dz, 1000.0, tan2), "edge {i}");
        }
        let t = b.refined_time_s();
        assert!(
            b.refined.trace.evaluation.feasible(),
            "{:?}",
            b.refined.trace.evaluation
        );
        assert!(t >= bound && t < bound * 1.02, "{t} vs the bound {bound}");
        assert!(b.lattice_time_s >= t, "{} vs {t}", b.lattice_time_s);
    }

    #[test]
    fn the_reference_dives_under_a_surface_current() {
        // 1.5 m/s against the route at the surface, e-folding 50 m: 0.2 m/s at S's and D's
        // 100 m, 0.0007 at the floor. Level at 100 m takes 50 km / (2 - 1.5 e^-2); diving to
        // the floor (two 400 m legs at 30 degrees cost 0.55 km more) gains 10 %.
        let s = deep(
            100.0,
            [60.0, 10.0],
            100.0,
            "[current]\nbackground_mps = [-1.5, 0.0]\ndecay_depth_m = 50.0\n",
        );
        let level = 50_000.0 / (2.0 - 1.5 * (-2.0f64).exp());
        let b = baseline(&s, &settings()).unwrap();
        let t = b.refined_time_s();
        let deep_bound = 50_000.0 / (2.0 + 1e-9);
        assert!(t < 0.95 * level && t > deep_bound, "{t} vs level {level}");
        let z = b.refined.trace.depths_m.as_ref().unwrap();
        let mid = z[z.len() / 2];
        assert!(mid > 450.0, "half way at {mid} m");
        let s = b.spline.cost_s();
        // The refinement stops within a few parts in 1e5 of the optimum: the spline may
        // come that close to it from the other side.
        assert!(
            s >= t * (1.0 - 1e-4) && s < level,
            "spline family {s} vs {t}"
        );
    }
}
