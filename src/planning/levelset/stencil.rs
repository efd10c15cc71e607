//! One Runge-Kutta stage of the level-set equation on the CPU, in f64: the reference that
//! `shaders/levelset.wgsl` mirrors function for function (`weno`, `hamiltonian`, `keep_out`, `stage`).
//!
//! `d phi/dt + V |grad phi| + c . grad phi = 0` (MODEL.md §18). Each one-sided derivative is
//! WENO5 (Jiang and Peng), fifth order where `phi` is smooth and still non-oscillatory at
//! the kinks where fronts meet behind an obstacle; `V |grad phi|` takes Osher and Sethian's
//! upwind choice for an outward speed and `c . grad phi` the side the current comes from.
//! Both are monotone in the one-sided derivatives, so their sum is too. Time is the
//! three-stage strong-stability-preserving Runge-Kutta of Shu and Osher; after every stage
//! `phi` inside the forbidden regions is raised to their signed distance, so no front enters
//! them ([`keep_out`]). Beside the edge of an obstacle that neither moves nor grows the
//! stencil reads ghosts carried over from the water outside instead of those held values
//! ([`super::walls`]).
//!
//! Nothing else touches `phi`: an earlier pass that lowered the inside of the front to
//! slope-0.8 cones from its eight neighbours (to undo the plateaus that the clamp above left)
//! quantised the front's normal to eight directions wherever a current strains `phi`, and on
//! a steady meandering jet put `T*` 0.14 % below the extremal shot by RK4, converging at
//! order 0.6 towards a wrong value (`tests/all/levelset.rs`, the jet).

use rayon::prelude::*;

use super::problem::Problem;
use super::walls;

/// One stage: `out = max(a phi_n + b (phi_s - dt H(phi_s, t_rate)), forbidden(t_keep))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage {
    pub a: f64,
    pub b: f64,
    pub dt: f64,
    /// When the current is taken for `H`.
    pub t_rate: f64,
    /// When the obstacles are placed for the forbidden regions.
    pub t_keep: f64,
}

impl Stage {
    /// The three stages of the step from `t` to `t + dt`.
    pub fn of_step(t: f64, dt: f64) -> [Stage; 3] {
        [
            Stage {
                a: 0.0,
                b: 1.0,
                dt,
                t_rate: t,
                t_keep: t + dt,
            },
            Stage {
                a: 0.75,
                b: 0.25,
                dt,
                t_rate: t + dt,
                t_keep: t + 0.5 * dt,
            },
            Stage {
                a: 1.0 / 3.0,
                b: 2.0 / 3.0,
                dt,
                t_rate: t + 0.5 * dt,
                t_keep: t + dt,
            },
        ]
    }
}

/// WENO5's one-sided derivative from the five differences `v` (upwind first).
///
/// The differences are first divided by their largest magnitude, which leaves the result
/// unchanged (Osher and Fedkiw's `eps = 1e-6 max v^2` scales with them) and keeps every
/// product within f32's range in the shader's twin; the weights `0.1 / q1, 0.6 / q2,
/// 0.3 / q3` (`q = (smoothness + eps)^2`) are taken over a common denominator, one division.
#[inline(always)]
pub fn weno(v: [f64; 5]) -> f64 {
    let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    let inv = 1.0 / scale;
    let [v1, v2, v3, v4, v5] = v.map(|x| x * inv);
    let p1 = v1 / 3.0 - 7.0 * v2 / 6.0 + 11.0 * v3 / 6.0;
    let p2 = -v2 / 6.0 + 5.0 * v3 / 6.0 + v4 / 3.0;
    let p3 = v3 / 3.0 + 5.0 * v4 / 6.0 - v5 / 6.0;
    let sq = |x: f64| x * x;
    let s1 = 13.0 / 12.0 * sq(v1 - 2.0 * v2 + v3) + 0.25 * sq(v1 - 4.0 * v2 + 3.0 * v3);
    let s2 = 13.0 / 12.0 * sq(v2 - 2.0 * v3 + v4) + 0.25 * sq(v2 - v4);
    let s3 = 13.0 / 12.0 * sq(v3 - 2.0 * v4 + v5) + 0.25 * sq(3.0 * v3 - 4.0 * v4 + v5);
    let eps = 1e-6;
    let (q1, q2, q3) = (sq(s1 + eps), sq(s2 + eps), sq(s3 + eps));
    let (a1, a2, a3) = (0.1 * q2 * q3, 0.6 * q1 * q3, 0.3 * q1 * q2);
    scale * (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
}

/// The backward and forward derivatives at the middle of the seven values whose six
/// differences (over the spacing) are `d`: WENO5 where `near` (the front is within
/// [`BAND_NODES`]), the first-order differences elsewhere.
#[inline(always)]
pub fn one_sided(d: [f64; 6], near: bool) -> (f64, f64) {
    if !near {
        return (d[2], d[3]);
    }
    let minus = weno([d[0], d[1], d[2], d[3], d[4]]);
    let plus = weno([d[5], d[4], d[3], d[2], d[1]]);
    (minus, plus)
}

/// Within this many node spacings of the front (`|phi|` below it) the derivatives are
/// WENO5's; farther they are first order, which is all that far from the zero level needs
/// (WENO's stencil reaches three spacings, so the front never reads them) and a quarter of
/// the cost: most nodes are far from the front.
pub const BAND_NODES: f64 = 8.0;

/// `V |grad phi| + c . grad phi` from the one-sided derivatives, each term upwinded.
#[inline]
pub fn hamiltonian(speed: f64, c: [f64; 2], dx: (f64, f64), dy: (f64, f64)) -> f64 {
    let gx = dx.0.max(0.0).powi(2) + dx.1.min(0.0).powi(2);
    let gy = dy.0.max(0.0).powi(2) + dy.1.min(0.0).powi(2);
    let ax = if c[0] > 0.0 { c[0] * dx.0 } else { c[0] * dx.1 };
    let ay = if c[1] > 0.0 { c[1] * dy.0 } else { c[1] * dy.1 };
    speed * (gx + gy).sqrt() + ax + ay
}

/// The six differences (over `h`) about index `i` of a line of `n` values `at(index)`,
/// the line's ends repeated.
#[inline]
fn differences(at: impl Fn(usize) -> f64, i: usize, n: usize, h: f64) -> [f64; 6] {
    let f: [f64; 7] = if i >= 3 && i + 3 < n {
        std::array::from_fn(|a| at(i + a - 3))
    } else {
        std::array::from_fn(|a| at((i + a).saturating_sub(3).min(n - 1)))
    };
    let inv = 1.0 / h;
    std::array::from_fn(|a| (f[a + 1] - f[a]) * inv)
}

/// A stage's value `next` at a node whose signed distance to the forbidden regions is
/// `forbidden` (positive inside): raised to it inside, so no front enters, and left as it
/// is outside.
///
/// Why not `max(next, forbidden)` everywhere: outside, where `forbidden` is minus the
/// distance to a wall, that raises the reached side's `phi` to the wall's shallow distance,
/// whose gradient points away from the wall rather than along the front; the stencil of a
/// front sliding along the wall reads it and the front comes late (a disc gone round:
/// +0.20 % at 0.5 cells, against +0.08 % so). The sign outside never depended on it.
#[inline(always)]
pub fn keep_out(next: f64, forbidden: f64) -> f64 {
    if forbidden > 0.0 {
        next.max(forbidden)
    } else {
        next
    }
}

/// One stage over every node, rows in parallel.
pub fn stage(p: &Problem, phi_n: &[f64], phi_s: &[f64], out: &mut [f64], s: Stage) {
    let l = p.lattice;
    let (nx, ny) = (l.nx, l.ny);
    let n = l.nodes();
    let (fa, fb, w) = p.bracket(s.t_rate);
    let band = BAND_NODES * l.h[0].max(l.h[1]);
    let discs = p.discs_at(s.t_keep, band);
    let walls = p.walls();
    out.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
        let line = &phi_s[j * nx..(j + 1) * nx];
        for (i, o) in row.iter_mut().enumerate() {
            let k = j * nx + i;
            let near = phi_s[k].abs() < band;
            let (dx, dy) = match walls::view(&l, phi_s, &walls, l.position(i, j)) {
                // Beside a wall: WENO on `phi` less the involute's part, the part's
                // gradient added back.
                Some(v) => {
                    let read = |a: usize, b: usize| walls::read(p, phi_s, a, b, &v);
                    let (mx, px) = one_sided(differences(|a| read(a, j), i, nx, l.h[0]), near);
                    let (my, py) = one_sided(differences(|b| read(i, b), j, ny, l.h[1]), near);
                    (
                        (mx + v.part[0], px + v.part[0]),
                        (my + v.part[1], py + v.part[1]),
                    )
                }
                None => (
                    one_sided(differences(|a| line[a], i, nx, l.h[0]), near),
                    one_sided(differences(|b| phi_s[b * nx + i], j, ny, l.h[1]), near),
                ),
            };
            let c = [
                (1.0 - w) * p.cu[fa * n + k] + w * p.cu[fb * n + k],
                (1.0 - w) * p.cv[fa * n + k] + w * p.cv[fb * n + k],
            ];
            let h = hamiltonian(p.speed, c, dx, dy);
            let next = s.a * phi_n[k] + s.b * (phi_s[k] - s.dt * h);
            *o = keep_out(next, p.forbidden_near(k, l.position(i, j), &discs));
        }
    });
}

/// The front's state on the CPU: `phi` and the two stage buffers, made once.
pub struct CpuFront {
    pub phi: Vec<f64>,
    s1: Vec<f64>,
    s2: Vec<f64>,
}

impl CpuFront {
    pub fn new(phi: Vec<f64>) -> CpuFront {
        let n = phi.len();
        CpuFront {
            phi,
            s1: vec![0.0; n],
            s2: vec![0.0; n],
        }
    }

    /// One step from `t` to `t + dt`.
    pub fn step(&mut self, p: &Problem, t: f64, dt: f64) {
        let [a, b, c] = Stage::of_step(t, dt);
        stage(p, &self.phi, &self.phi, &mut self.s1, a);
        stage(p, &self.phi, &self.s1, &mut self.s2, b);
        stage(p, &self.phi, &self.s2, &mut self.s1, c);
        std::mem::swap(&mut self.phi, &mut self.s1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weno_is_exact_on_a_line_and_a_parabola_where_smooth() {
        // phi = 3 x: every difference 3.
        let line = |a: usize| 3.0 * a as f64 * 0.5;
        let (m, p) = one_sided(differences(line, 3, 7, 0.5), true);
        assert!((m - 3.0).abs() < 1e-12 && (p - 3.0).abs() < 1e-12);
        // At the line's end the end value repeats: the forward derivative still sees the line.
        let (_, p) = one_sided(differences(line, 0, 7, 0.5), true);
        assert!((p - 3.0).abs() < 1e-9, "{p}");
        // phi = x^2 at x = 0..6 (h = 1), middle x = 3: the exact derivative is 6; the
        // one-sided WENO derivatives of a parabola are within the smoothness weights' error.
        let (m, p) = one_sided(differences(|a| (a as f64).powi(2), 3, 7, 1.0), true);
        assert!((m - 6.0).abs() < 1e-2 && (p - 6.0).abs() < 1e-2, "{m} {p}");
    }

    #[test]
    fn the_hamiltonian_upwinds_both_terms() {
        // A front moving right: phi = -x near it, derivatives -1; V = 2 gives 2.
        assert_eq!(hamiltonian(2.0, [0.0, 0.0], (-1.0, -1.0), (0.0, 0.0)), 2.0);
        // A current of 0.5 to the right takes the backward derivative: -0.5.
        assert_eq!(
            hamiltonian(2.0, [0.5, 0.0], (-1.0, -3.0), (0.0, 0.0)),
            2.0 * 3.0 - 0.5
        );
        // A kink (minus derivative > 0 > plus derivative) takes both sides' magnitudes.
        let h = hamiltonian(1.0, [0.0, 0.0], (3.0, -4.0), (0.0, 0.0));
        assert!((h - 5.0).abs() < 1e-12);
    }
}
