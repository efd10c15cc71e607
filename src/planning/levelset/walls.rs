//! What the stencil reads at a node just inside the disc of an obstacle that neither moves
//! nor grows: a ghost carried over from the water outside, in place of the node's own value
//! (which [`keep_out`] holds at the positive distance into the disc). The CPU reference of
//! `near_a_wall`, `read_node`, `ghost_value` and `involute` in `shaders/levelset.wgsl`.
//!
//! Why: held at its distance, the edge is a boundary whose nodes are never reached, and the
//! scheme carries that out into the water wherever a current flows off the edge (the
//! advection term's upwind difference reads the disc's side), as it would an inflow
//! boundary's value. But the vehicle may hold station on the edge against such a current,
//! so the water beside the edge is reached as the water farther out is. And behind a disc
//! the front is the involute of its edge, `phi ~ n^(3/2)` in the distance `n` off it, whose
//! slope `sqrt(2 n / r)` no difference across the edge resolves: read as held, the front
//! sliding round the edge lags. On `paper-fixed` (a vortex flowing off the last obstacle
//! towards D) `T*` was 0.50 % late at 0.5 cells, and 0.88 % in still water round a disc of
//! 4 cells to a goal a cell off it; with the ghosts +0.010 % and +0.098 %.
//!
//! The ghost at depth `e` on the normal `nu` through it comes from `phi` at `A` and
//! `B = A + h nu` outside, `A` [`NEAR_NODES`] spacings off the edge (so that no corner of
//! their bilinear cells is inside). It is the larger of two continuations: the straight line
//! through them, which goes on rising where `phi` rises towards the edge (a front arriving
//! head on: the disc never looks reached first, and no front is reflected off it), and the
//! involute's profile fitted to them ([`involute`]), continued along its tangent from the
//! reading node's own distance off the edge, so that the reader's difference across the edge
//! is the profile's slope where it stands (a front sliding along the edge).
//!
//! A disc that moves or grows keeps its held values: a node that leaves a disc's trailing
//! side must be reached anew, and ghosts read there let the front through a moving disc
//! (measured: a moving obstacle timed to block the route was crossed). Only nodes within
//! [`depth`] of the edge are ghosts, so that on a disc a few spacings across no ghost is
//! carried over from its far side.
//!
//! [`keep_out`]: super::stencil::keep_out

use super::problem::{Lattice, Problem};

/// `A`'s distance off the edge, in node spacings: more than the diagonal of a cell.
pub const NEAR_NODES: f64 = 1.5;

/// Ghosts reach this many spacings into a disc (WENO5's stencil reads three).
pub const DEPTH_NODES: f64 = 3.5;

/// A disc that neither moves nor grows, as the reads need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    pub centre: [f64; 2],
    pub radius: f64,
    /// How deep its ghosts reach ([`depth`]).
    pub depth: f64,
    /// `(radius + 3 spacings)^2`: a node farther from the centre reads no ghost.
    pub reach2: f64,
}

/// The depth to which a disc of `radius` holds ghosts on lattice `l`: [`DEPTH_NODES`]
/// spacings, and no more than half the radius.
#[inline]
pub fn depth(l: &Lattice, radius: f64) -> f64 {
    (DEPTH_NODES * l.h[0].max(l.h[1])).min(0.5 * radius)
}

impl Problem {
    /// The walls of the obstacles that neither move nor grow.
    pub fn walls(&self) -> Vec<Wall> {
        let reach = 3.0 * self.lattice.h[0].max(self.lattice.h[1]);
        self.obstacles
            .iter()
            .filter(|o| !o.is_dynamic())
            .map(|o| Wall {
                centre: o.center,
                radius: o.radius0,
                depth: depth(&self.lattice, o.radius0),
                reach2: (o.radius0 + reach).powi(2),
            })
            .collect()
    }
}

/// Whether the stencil about `p` (cells) may read a ghost of `walls`.
#[inline]
pub fn near_a_wall(p: [f64; 2], walls: &[Wall]) -> bool {
    walls.iter().any(|w| {
        let (dx, dy) = (p[0] - w.centre[0], p[1] - w.centre[1]);
        dx * dx + dy * dy < w.reach2
    })
}

/// The involute's profile off a circle of radius `r`, `n` out from it: how far behind the
/// edge's point abreast a front that left the edge tangentially lies (`L - r atan(L / r)`,
/// `L` the tangent's length), and its slope `L / (r + n)`.
#[inline]
pub fn involute(r: f64, n: f64) -> (f64, f64) {
    let l = (n * (2.0 * r + n)).sqrt();
    (l - r * l.atan2(r), l / (r + n))
}

/// The ghost at `q` (cells), inside `w` at `rho > 0` from its centre, as read from a node
/// `delta` outside the edge: the larger of the straight line through `phi(A)` and `phi(B)`
/// and the involute's profile fitted to them, continued along its tangent from `delta`.
#[inline]
pub fn ghost_value(l: &Lattice, phi: &[f64], w: &Wall, q: [f64; 2], rho: f64, delta: f64) -> f64 {
    let h = l.h[0].max(l.h[1]);
    let nu = [(q[0] - w.centre[0]) / rho, (q[1] - w.centre[1]) / rho];
    let r = w.radius;
    let along = |s: f64| {
        l.interpolate(
            phi,
            [w.centre[0] + (r + s) * nu[0], w.centre[1] + (r + s) * nu[1]],
        )
    };
    let (a, b) = (NEAR_NODES * h, (NEAR_NODES + 1.0) * h);
    let (fa, fb) = (along(a), along(b));
    let e = r - rho;
    let linear = fa + (a + e) * (fa - fb) / h;
    let ((ga, _), (gb, _)) = (involute(r, a), involute(r, b));
    let kappa = (fb - fa) / (gb - ga);
    let d = delta.max(0.0);
    let (gd, slope) = involute(r, d);
    let profile = fa + kappa * (gd - ga - slope * (d + e));
    linear.max(profile)
}

/// What the stencil about `reader` (cells) reads at node `(i, j)`: a ghost where the node
/// is within a wall's [`depth`] of its edge (and outside what is always forbidden), its own
/// value elsewhere.
#[inline]
pub fn read(p: &Problem, phi: &[f64], i: usize, j: usize, walls: &[Wall], reader: [f64; 2]) -> f64 {
    let l = &p.lattice;
    let k = j * l.nx + i;
    if p.forbidden[k] > 0.0 {
        return phi[k];
    }
    let q = l.position(i, j);
    for w in walls {
        let rho = (q[0] - w.centre[0]).hypot(q[1] - w.centre[1]);
        let e = w.radius - rho;
        if e <= 0.0 {
            continue;
        }
        if e > w.depth || rho == 0.0 {
            return phi[k];
        }
        let delta = (reader[0] - w.centre[0]).hypot(reader[1] - w.centre[1]) - w.radius;
        return ghost_value(l, phi, w, q, rho, delta);
    }
    phi[k]
}

/// `phi` with every ghost node set to its ghost as read from the node itself (`delta` 0:
/// the profile level with the edge): what the goal's crossing and the path tracked back
/// see, so that a goal beside an edge is reached when the water there is.
pub fn with_ghosts(p: &Problem, phi: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend_from_slice(phi);
    let walls = p.walls();
    let l = &p.lattice;
    for w in &walls {
        let r = w.radius;
        let (lo, hi) = (
            l.locate([w.centre[0] - r, w.centre[1] - r]),
            l.locate([w.centre[0] + r, w.centre[1] + r]),
        );
        for j in lo.2..=(hi.2 + 1).min(l.ny - 1) {
            for i in lo.0..=(hi.0 + 1).min(l.nx - 1) {
                let q = l.position(i, j);
                let rho = (q[0] - w.centre[0]).hypot(q[1] - w.centre[1]);
                if rho < r && r - rho <= w.depth {
                    out[j * l.nx + i] = read(p, phi, i, j, &walls, q);
                }
            }
        }
    }
}
