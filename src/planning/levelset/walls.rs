//! What the stencil reads beside the edge of an obstacle that neither moves nor grows. The
//! CPU reference of `view_of`, `read_node`, `ghost`, `kappa_on` and `involute` in
//! `shaders/levelset.wgsl`.
//!
//! Behind a disc the front is the involute of its edge: `phi = alpha + kappa g(n)` in the
//! distance `n` off the edge, `g` the involute's profile ([`involute`], `~ n^(3/2)`), whose
//! slope `sqrt(2 n / r)` no polynomial through nodes across the edge resolves. So a node
//! within three spacings of a wall ([`view`]) differentiates `phi - kappa g(n)`, which is
//! smooth there, by WENO, and adds the part's gradient `kappa g'(n) nu` back (subtracting
//! the singularity); `kappa` is the profile fitted to `phi` at `A` and `B`, 1.5 and 2.5
//! spacings off the edge on the reader's normal (no corner of their bilinear cells is
//! inside), and 0 where `phi` does not rise away from the edge (a front arriving head on).
//! The disc's nodes within [`depth`] of the edge are read as ghosts ([`ghost`]): the larger
//! of the straight line through `phi(A)` and `phi(B)` (which goes on rising where a front
//! arrives head on, so the disc never looks reached first and no front is reflected) and
//! the level of `phi(A)` less its part (the smooth part continued flat across the edge).
//!
//! Why not the disc's held values ([`keep_out`], the positive distance into it): read by
//! the stencil they make the edge a boundary that is never reached, which a current flowing
//! off the edge carries out into the water as an inflow boundary's value, though the
//! vehicle may hold station on the edge against it; and they read the involute as flat
//! across the edge, so the front sliding round it lags. On `paper-fixed` (a vortex flowing
//! off the last obstacle towards D) `T*` was 0.50 % late at 0.5 cells, and 0.88 % in still
//! water round a disc of 4 cells to a goal a cell off it; now +0.035 % and +0.073 %.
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

/// The involute is taken out only where the disc's radius spans this many spacings: on a
/// coarser lattice `B` lies more than 0.6 radii off the edge, where the front is no longer
/// the edge's involute, and the fitted weight made `T*` early (paper-fixed at 2 cells, two
/// spacings across the radius: -0.46 %, so that the study could observe no order and its
/// estimate was 320 s; without the part there +1.5 % late, and the estimate 12 s).
pub const RESOLVED_NODES: f64 = 4.0;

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

/// The involute's profile off a circle of radius `r`, `n` out from it: how far behind the
/// edge's point abreast a front that left the edge tangentially lies (`L - r atan(L / r)`,
/// `L` the tangent's length), and its slope `L / (r + n)`.
#[inline]
pub fn involute(r: f64, n: f64) -> (f64, f64) {
    let l = (n * (2.0 * r + n)).sqrt();
    (l - r * l.atan2(r), l / (r + n))
}

/// `A`'s and `B`'s distances off the edge on lattice `l`.
#[inline]
fn samples(l: &Lattice) -> (f64, f64) {
    let h = l.h[0].max(l.h[1]);
    (NEAR_NODES * h, (NEAR_NODES + 1.0) * h)
}

/// `phi` (bilinear) at `A` and `B` on the normal `nu` of `w`.
#[inline]
fn at_a_and_b(l: &Lattice, phi: &[f64], w: &Wall, nu: [f64; 2]) -> (f64, f64) {
    let (a, b) = samples(l);
    let at = |s: f64| {
        let r = w.radius + s;
        l.interpolate(phi, [w.centre[0] + r * nu[0], w.centre[1] + r * nu[1]])
    };
    (at(a), at(b))
}

/// The involute's weight on the normal `nu` of `w`: the profile fitted to `phi` at `A` and
/// `B`; none (0) where `phi` does not rise away from the edge (a front arriving head on,
/// or none yet) or the disc spans fewer than [`RESOLVED_NODES`] spacings.
#[inline]
pub fn kappa(l: &Lattice, phi: &[f64], w: &Wall, nu: [f64; 2]) -> f64 {
    let (a, b) = samples(l);
    if w.radius < RESOLVED_NODES * l.h[0].max(l.h[1]) {
        return 0.0;
    }
    let (fa, fb) = at_a_and_b(l, phi, w, nu);
    ((fb - fa) / (involute(w.radius, b).0 - involute(w.radius, a).0)).max(0.0)
}

/// The ghost `e` deep on the normal `nu` of `w`, the involute's part of weight `kappa` taken
/// out: the larger of the straight line through `phi(A)` and `phi(B)` and the level of
/// `phi(A)` less its part.
#[inline]
pub fn ghost(l: &Lattice, phi: &[f64], w: &Wall, nu: [f64; 2], e: f64, kappa: f64) -> f64 {
    let (a, b) = samples(l);
    let (fa, fb) = at_a_and_b(l, phi, w, nu);
    let linear = fa + (a + e) * (fa - fb) / (b - a);
    linear.max(fa - kappa * involute(w.radius, a).0)
}

/// A reader's view of its nearest wall: the involute's weight on its normal, and the
/// gradient of that part where it stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub wall: Wall,
    pub kappa: f64,
    pub part: [f64; 2],
}

/// The view of the node at `reader` (cells, outside every wall) of the nearest wall within
/// reach; `None` where there is none.
pub fn view(l: &Lattice, phi: &[f64], walls: &[Wall], reader: [f64; 2]) -> Option<View> {
    let mut nearest: Option<(f64, &Wall)> = None;
    for w in walls {
        let (dx, dy) = (reader[0] - w.centre[0], reader[1] - w.centre[1]);
        let r2 = dx * dx + dy * dy;
        if r2 >= w.reach2 {
            continue;
        }
        let n = r2.sqrt() - w.radius;
        if n < 0.0 {
            return None;
        }
        if nearest.is_none_or(|(m, _)| n < m) {
            nearest = Some((n, w));
        }
    }
    let (n, w) = nearest?;
    let rho = n + w.radius;
    let nu = [
        (reader[0] - w.centre[0]) / rho,
        (reader[1] - w.centre[1]) / rho,
    ];
    let kappa = kappa(l, phi, w, nu);
    let slope = involute(w.radius, n).1;
    Some(View {
        wall: *w,
        kappa,
        part: [kappa * slope * nu[0], kappa * slope * nu[1]],
    })
}

/// What a reader with view `v` reads at node `(i, j)`: outside the wall `phi` less the
/// involute's part, inside it within [`depth`] the [`ghost`] (the part is 0 inside), deeper
/// (or where always forbidden) the held value.
#[inline]
pub fn read(p: &Problem, phi: &[f64], i: usize, j: usize, v: &View) -> f64 {
    let l = &p.lattice;
    let k = j * l.nx + i;
    let q = l.position(i, j);
    let w = &v.wall;
    let rho = (q[0] - w.centre[0]).hypot(q[1] - w.centre[1]);
    let n = rho - w.radius;
    if n >= 0.0 {
        return phi[k] - v.kappa * involute(w.radius, n).0;
    }
    if p.forbidden[k] > 0.0 || -n > w.depth || rho == 0.0 {
        return phi[k];
    }
    let nu = [(q[0] - w.centre[0]) / rho, (q[1] - w.centre[1]) / rho];
    ghost(l, phi, w, nu, -n, v.kappa)
}

/// `phi` with every node within a wall's [`depth`] set to its [`ghost`] on its own normal
/// (the involute's weight there, the part 0 at the edge): what the goal's crossing and the
/// path tracked back see, so that a goal beside an edge is reached when the water there is.
pub fn with_ghosts(p: &Problem, phi: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend_from_slice(phi);
    let l = &p.lattice;
    for w in &p.walls() {
        let r = w.radius;
        let (lo, hi) = (
            l.locate([w.centre[0] - r, w.centre[1] - r]),
            l.locate([w.centre[0] + r, w.centre[1] + r]),
        );
        for j in lo.2..=(hi.2 + 1).min(l.ny - 1) {
            for i in lo.0..=(hi.0 + 1).min(l.nx - 1) {
                let k = j * l.nx + i;
                let q = l.position(i, j);
                let rho = (q[0] - w.centre[0]).hypot(q[1] - w.centre[1]);
                if rho > 0.0 && rho < r && r - rho <= w.depth && p.forbidden[k] <= 0.0 {
                    let nu = [(q[0] - w.centre[0]) / rho, (q[1] - w.centre[1]) / rho];
                    out[k] = ghost(l, phi, w, nu, r - rho, kappa(l, phi, w, nu));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::scenario::MovingDisc;

    #[test]
    fn the_involute_profile_is_the_tangents_length_less_the_arc() {
        // 5 from the centre of a circle of radius 4: the tangent is 3 long, and it touches
        // acos(4/5) round from the point abreast; the slope is sin of that angle, 3/5.
        let (g, s) = involute(4.0, 1.0);
        assert!((g - (3.0 - 4.0 * (0.8f64).acos())).abs() < 1e-12, "{g}");
        assert!((s - 0.6).abs() < 1e-12);
        assert_eq!(involute(4.0, 0.0), (0.0, 0.0));
    }

    /// On the field behind a disc in still water, `phi = r theta + g(n)` (its edge's
    /// involute), a reader beside the edge finds the weight 1 and reads `r theta`, smooth,
    /// outside the disc and in its ghosts.
    #[test]
    fn a_reader_beside_the_edge_reads_the_field_less_its_involute() {
        let lattice = Lattice::new(20.0, 20.0, 0.25);
        let (c, r) = ([10.0, 10.0], 4.0);
        let n = lattice.nodes();
        let mut phi = vec![0.0; n];
        for j in 0..lattice.ny {
            for i in 0..lattice.nx {
                let p = lattice.position(i, j);
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                let rho = dx.hypot(dy);
                let theta = dy.atan2(dx);
                phi[j * lattice.nx + i] = r * theta + involute(r, (rho - r).max(0.0)).0;
            }
        }
        let p = Problem {
            lattice,
            speed: 1.0,
            frame_times: vec![0.0],
            cu: vec![0.0; n],
            cv: vec![0.0; n],
            step_frames: 1,
            forbidden: vec![-1.0; n],
            obstacles: vec![MovingDisc {
                center: c,
                velocity: [0.0, 0.0],
                radius0: r,
                growth: 0.0,
                depth_m: None,
            }],
            start: [0.0, 0.0],
            goal: [1.0, 1.0],
        };
        let walls = p.walls();
        // The node at (10, 14.25): a quarter of a cell north of the edge, theta = pi / 2.
        let (i, j) = (3 + 40, 3 + 57);
        let here = lattice.position(i, j);
        let v = view(&lattice, &phi, &walls, here).expect("beside the edge");
        // 1 but for the bilinear interpolation of the convex profile at A and B (0.990).
        assert!((v.kappa - 1.0).abs() < 2e-2, "{}", v.kappa);
        let level = |i: usize, j: usize| {
            let q = lattice.position(i, j);
            r * (q[1] - c[1]).atan2(q[0] - c[0])
        };
        // Outside (the reader and the node east of it) and inside (a ghost two nodes down).
        for (a, b, tol) in [(i, j, 2e-3), (i + 1, j, 2e-3), (i, j - 2, 1e-2)] {
            let got = read(&p, &phi, a, b, &v);
            assert!(
                (got - level(a, b)).abs() < tol,
                "({a}, {b}): {got} vs {}",
                level(a, b)
            );
        }
        // The part's gradient: g'(0.25) north.
        assert!((v.part[1] - v.kappa * involute(r, 0.25).1).abs() < 1e-9 && v.part[0].abs() < 1e-9);
        // Far from the disc there is no view.
        assert!(view(&lattice, &phi, &walls, [1.0, 1.0]).is_none());
    }
}
