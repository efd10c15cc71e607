//! What the driver keeps of the evolving front, step by step: the arrival-time field (when
//! each node was first reached), the front's value at the goal, and snapshots of `phi` to
//! track the optimal path back from the goal (MODEL.md §18: `x' = V n + c` backwards in
//! time, `n` the front's outward normal).

use super::problem::{Lattice, Problem};
use crate::model::field::CurrentField;

/// At most this many snapshots are kept: past it every other one is dropped and only every
/// `2 stride`-th step is kept from then on, so a long run costs bounded memory (the normal
/// varies slowly in time; the path is tracked with it interpolated between snapshots).
const MAX_SNAPSHOTS: usize = 256;

/// `phi` at some of the steps, in f32 (a direction is all that is read from them).
pub struct Snapshots {
    pub lattice: Lattice,
    times: Vec<f64>,
    phis: Vec<Vec<f32>>,
    stride: usize,
    seen: usize,
}

impl Snapshots {
    pub fn new(lattice: Lattice) -> Snapshots {
        Snapshots {
            lattice,
            times: Vec::new(),
            phis: Vec::new(),
            stride: 1,
            seen: 0,
        }
    }

    /// Offers the front at `t`; `last` keeps it whatever the stride (the arrival's step).
    pub fn offer(&mut self, t: f64, phi: &[f64], last: bool) {
        let keep = self.seen.is_multiple_of(self.stride) || last;
        self.seen += 1;
        if !keep {
            return;
        }
        self.times.push(t);
        self.phis.push(phi.iter().map(|&x| x as f32).collect());
        if self.times.len() > MAX_SNAPSHOTS {
            let mut k = 0;
            self.times.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            let mut k = 0;
            self.phis.retain(|_| {
                k += 1;
                k % 2 == 1
            });
            self.stride *= 2;
        }
    }

    /// The gradient of snapshot `s` at `p` (bilinear between nodes): at each node central
    /// differences, except on a ridge, where two fronts met (the backward difference rises
    /// and the forward one falls): there the steeper side, the backward one on a tie. A
    /// central difference would average the two arriving fronts' normals into one that
    /// neither path follows: behind an obstacle, on the line where the fronts that went
    /// round either side meet, it points the path back into the obstacle.
    fn gradient(&self, s: usize, p: [f64; 2]) -> [f64; 2] {
        let l = self.lattice;
        let phi = &self.phis[s];
        let (i, fx, j, fy) = l.locate(p);
        let at = |i: usize, j: usize| phi[j * l.nx + i] as f64;
        let slope = |before: f64, here: f64, after: f64, h: f64| {
            let (back, fore) = ((here - before) / h, (after - here) / h);
            if back > 0.0 && fore < 0.0 {
                if back >= -fore { back } else { fore }
            } else {
                0.5 * (back + fore)
            }
        };
        let g = |i: usize, j: usize| {
            let (il, ir) = (i.saturating_sub(1), (i + 1).min(l.nx - 1));
            let (jd, ju) = (j.saturating_sub(1), (j + 1).min(l.ny - 1));
            let central = |a: f64, b: f64, n: usize, h: f64| (b - a) / (n as f64 * h);
            [
                if il < i && ir > i {
                    slope(at(il, j), at(i, j), at(ir, j), l.h[0])
                } else {
                    central(at(il, j), at(ir, j), ir - il, l.h[0])
                },
                if jd < j && ju > j {
                    slope(at(i, jd), at(i, j), at(i, ju), l.h[1])
                } else {
                    central(at(i, jd), at(i, ju), ju - jd, l.h[1])
                },
            ]
        };
        let (a, b, c, d) = (g(i, j), g(i + 1, j), g(i, j + 1), g(i + 1, j + 1));
        std::array::from_fn(|q| {
            (1.0 - fy) * ((1.0 - fx) * a[q] + fx * b[q]) + fy * ((1.0 - fx) * c[q] + fx * d[q])
        })
    }

    /// The front's outward normal at `p` at `t` (gradients blended between the snapshots
    /// that bracket `t`); `None` where the gradient vanishes.
    pub fn normal(&self, p: [f64; 2], t: f64) -> Option<[f64; 2]> {
        if self.times.is_empty() {
            return None;
        }
        let k = self.times.partition_point(|&a| a <= t);
        let g = if k == 0 {
            self.gradient(0, p)
        } else if k == self.times.len() {
            self.gradient(k - 1, p)
        } else {
            let (t0, t1) = (self.times[k - 1], self.times[k]);
            let w = (t - t0) / (t1 - t0);
            let (a, b) = (self.gradient(k - 1, p), self.gradient(k, p));
            [(1.0 - w) * a[0] + w * b[0], (1.0 - w) * a[1] + w * b[1]]
        };
        let norm = g[0].hypot(g[1]);
        (norm > 1e-12).then(|| [g[0] / norm, g[1] / norm])
    }
}

/// The optimal path tracked back from the goal reached at `arrival`: Heun steps of `dt`
/// of `x' = V n + c` backwards to the first front at `t0`, then S at 0. Points are
/// `[x, y, t]` (cells, seconds), in time order.
pub fn track_back(
    p: &Problem,
    snaps: &Snapshots,
    field: &dyn CurrentField,
    cell_size_m: f64,
    arrival: f64,
    t0: f64,
    dt: f64,
) -> Vec<[f64; 3]> {
    let velocity = |x: [f64; 2], t: f64| {
        let c = field.velocity(t, x);
        let c = if c[0].is_finite() && c[1].is_finite() {
            [c[0] / cell_size_m, c[1] / cell_size_m]
        } else {
            [0.0, 0.0]
        };
        let n = snaps.normal(x, t).unwrap_or_else(|| {
            let (dx, dy) = (x[0] - p.start[0], x[1] - p.start[1]);
            let r = dx.hypot(dy).max(1e-12);
            [dx / r, dy / r]
        });
        [p.speed * n[0] + c[0], p.speed * n[1] + c[1]]
    };
    let mut x = p.goal;
    let mut t = arrival;
    let mut out = vec![[x[0], x[1], t]];
    // A bound on the steps, so that no field makes it loop: the run's own step count, twice.
    let limit = 2 * ((arrival - t0) / dt).ceil() as usize + 2;
    for _ in 0..limit {
        if t <= t0 {
            break;
        }
        let h = dt.min(t - t0);
        let f0 = velocity(x, t);
        let x1 = [x[0] - h * f0[0], x[1] - h * f0[1]];
        let f1 = velocity(x1, t - h);
        x = [
            x[0] - 0.5 * h * (f0[0] + f1[0]),
            x[1] - 0.5 * h * (f0[1] + f1[1]),
        ];
        t -= h;
        out.push([x[0], x[1], t]);
    }
    out.push([p.start[0], p.start[1], 0.0]);
    out.reverse();
    out
}
