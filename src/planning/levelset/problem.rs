//! The level-set problem as data both backends step: the node lattice over the domain, the
//! current at every node at the field's own frame times, the forbidden regions that do not
//! move (outside the domain, land) as one signed distance, the obstacles, and the first
//! front. The CPU stencil reads it as it is; the GPU packs it into buffers in f32.

use crate::model::field::CurrentField;
use crate::model::scenario::{MovingDisc, Scenario};

/// Nodes beyond the domain on every side: WENO5's stencil reaches three nodes either way,
/// and these nodes are always forbidden, so no front ever touches the lattice's edge.
pub const GHOST: usize = 3;

/// A regular lattice of nodes over the domain, `GHOST` more on every side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    pub nx: usize,
    pub ny: usize,
    /// Node spacing, cells: the domain's width and height divided into whole intervals.
    pub h: [f64; 2],
}

impl Lattice {
    /// The lattice of spacing at most `resolution` cells over `width x height` cells.
    pub fn new(width: f64, height: f64, resolution: f64) -> Lattice {
        let ix = (width / resolution).ceil().max(1.0) as usize;
        let iy = (height / resolution).ceil().max(1.0) as usize;
        Lattice {
            nx: ix + 1 + 2 * GHOST,
            ny: iy + 1 + 2 * GHOST,
            h: [width / ix as f64, height / iy as f64],
        }
    }

    pub fn nodes(&self) -> usize {
        self.nx * self.ny
    }

    /// Where node `(i, j)` lies, cells.
    #[inline]
    pub fn position(&self, i: usize, j: usize) -> [f64; 2] {
        [
            (i as f64 - GHOST as f64) * self.h[0],
            (j as f64 - GHOST as f64) * self.h[1],
        ]
    }

    /// The lattice cell holding `p` (cells) and the fractions within it, clamped to the
    /// lattice.
    #[inline]
    pub fn locate(&self, p: [f64; 2]) -> (usize, f64, usize, f64) {
        let axis = |x: f64, h: f64, n: usize| {
            let s = (x / h + GHOST as f64).clamp(0.0, (n - 1) as f64);
            let i = (s.floor() as usize).min(n - 2);
            (i, s - i as f64)
        };
        let (i, fx) = axis(p[0], self.h[0], self.nx);
        let (j, fy) = axis(p[1], self.h[1], self.ny);
        (i, fx, j, fy)
    }

    /// A node field's bilinear value at `p` (cells).
    pub fn interpolate(&self, field: &[f64], p: [f64; 2]) -> f64 {
        let (i, fx, j, fy) = self.locate(p);
        let k = j * self.nx + i;
        let (a, b, c, d) = (
            field[k],
            field[k + 1],
            field[k + self.nx],
            field[k + self.nx + 1],
        );
        (1.0 - fy) * ((1.0 - fx) * a + fx * b) + fy * ((1.0 - fx) * c + fx * d)
    }
}

/// Everything a step needs besides the front itself, in cells and seconds.
#[derive(Debug, Clone)]
pub struct Problem {
    pub lattice: Lattice,
    /// The vehicle's speed, cells/s.
    pub speed: f64,
    /// The times of the current's frames, seconds after the start (one for a steady field).
    pub frame_times: Vec<f64>,
    /// The current at every node at every frame time, cells/s, `[frame][node]`; 0 on land.
    /// Between frame times the current at a fixed point is linear in time (MODEL.md §15),
    /// so the lattice's current is these values interpolated, exactly; before the first
    /// and after the last the nearest frame holds.
    pub cu: Vec<f64>,
    pub cv: Vec<f64>,
    /// The frames the time step is sized over ([`Problem::time_step`]): those a plan reads,
    /// up to MODEL.md §17's bound on the arrival, so that a scenario read to that bound and
    /// one read whole step alike (and a plan seeded from the level set is the one every
    /// frame gives). The front reaches D before that bound, as every path of the planners
    /// does, so it never steps on the frames past them.
    pub step_frames: usize,
    /// The signed distance (cells) to what is always forbidden, positive inside it: outside
    /// the domain, and land (its edge halfway between a land node and a water node).
    pub forbidden: Vec<f64>,
    pub obstacles: Vec<MovingDisc>,
    pub start: [f64; 2],
    pub goal: [f64; 2],
}

impl Problem {
    /// The problem of `scenario` on a lattice of spacing `resolution` cells.
    pub fn new(scenario: &Scenario, field: &dyn CurrentField, resolution: f64) -> Problem {
        let d = &scenario.domain;
        let lattice = Lattice::new(d.width, d.height, resolution);
        let n = lattice.nodes();
        let (mut xs, mut ys) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for j in 0..lattice.ny {
            for i in 0..lattice.nx {
                let [x, y] = lattice.position(i, j);
                xs.push(x);
                ys.push(y);
            }
        }
        let frame_times = match &scenario.current.grid {
            Some(g) if !g.is_steady() => g.times_s.clone(),
            _ => vec![0.0],
        };
        let cell = d.cell_size_m;
        let (mut cu, mut cv) = (
            vec![0.0; n * frame_times.len()],
            vec![0.0; n * frame_times.len()],
        );
        field.velocities_at_times(&frame_times, &xs, &ys, &mut cu, &mut cv);
        for (u, v) in cu.iter_mut().zip(cv.iter_mut()) {
            // NaN on land: no front enters it, so any value serves; 0 keeps the CFL bound
            // honest.
            *u = if u.is_finite() { *u / cell } else { 0.0 };
            *v = if v.is_finite() { *v / cell } else { 0.0 };
        }
        let mut forbidden: Vec<f64> = xs
            .iter()
            .zip(&ys)
            .map(|(&x, &y)| (-x).max(x - d.width).max(-y).max(y - d.height))
            .collect();
        if field.has_land() {
            let land: Vec<bool> = xs
                .iter()
                .zip(&ys)
                .map(|(&x, &y)| field.is_land([x, y]))
                .collect();
            let to_land = distance_to(&land, lattice, true);
            let to_water = distance_to(&land, lattice, false);
            let half = 0.5 * lattice.h[0].min(lattice.h[1]);
            for k in 0..n {
                let s = if land[k] {
                    to_water[k] - half
                } else {
                    half - to_land[k]
                };
                forbidden[k] = forbidden[k].max(s);
            }
        }
        let step_frames = match &scenario.current.grid {
            Some(g) if !g.is_steady() => frames_to_arrival_bound(scenario, g),
            _ => frame_times.len(),
        };
        Problem {
            lattice,
            speed: scenario.speed_mps / cell,
            frame_times,
            step_frames,
            cu,
            cv,
            forbidden,
            obstacles: scenario
                .obstacles
                .iter()
                .map(|o| o.in_cells(cell))
                .collect(),
            start: scenario.start,
            goal: scenario.goal,
        }
    }

    /// The frame pair bracketing `t` and the later one's weight (the nearest holds outside).
    #[inline]
    pub fn bracket(&self, t: f64) -> (usize, usize, f64) {
        let f = &self.frame_times;
        let n = f.len();
        if n == 1 || t <= f[0] {
            return (0, 0, 0.0);
        }
        if t >= f[n - 1] {
            return (n - 1, n - 1, 0.0);
        }
        let k = f.partition_point(|&a| a <= t) - 1;
        (k, k + 1, (t - f[k]) / (f[k + 1] - f[k]))
    }

    /// The lattice's current at node `k` at time `t`, cells/s.
    #[inline]
    pub fn current(&self, k: usize, t: f64) -> [f64; 2] {
        let (a, b, w) = self.bracket(t);
        let n = self.lattice.nodes();
        [
            (1.0 - w) * self.cu[a * n + k] + w * self.cu[b * n + k],
            (1.0 - w) * self.cv[a * n + k] + w * self.cv[b * n + k],
        ]
    }

    /// The signed distance to every forbidden region at node `k` at time `t` (cells,
    /// positive inside): a front is kept out by `phi >= forbidden`.
    #[inline]
    pub fn forbidden_at(&self, k: usize, p: [f64; 2], t: f64) -> f64 {
        let mut s = self.forbidden[k];
        for o in &self.obstacles {
            let (c, r) = o.at(t);
            s = s.max(r - (p[0] - c[0]).hypot(p[1] - c[1]));
        }
        s
    }

    /// The obstacles' discs at `t` as `[cx, cy, r, (r + band)^2]`: a disc is only looked at
    /// from nodes within `band` of it, since farther its distance is deeper than any value
    /// the front reads (far inside the front, raising `phi` to it changes nothing that
    /// matters; outside it the front's own value is the larger).
    pub fn discs_at(&self, t: f64, band: f64) -> Vec<[f64; 4]> {
        self.obstacles
            .iter()
            .map(|o| {
                let (c, r) = o.at(t);
                [c[0], c[1], r, (r + band).powi(2)]
            })
            .collect()
    }

    /// [`Problem::forbidden_at`] with the discs of [`Problem::discs_at`].
    #[inline]
    pub fn forbidden_near(&self, k: usize, p: [f64; 2], discs: &[[f64; 4]]) -> f64 {
        let mut s = self.forbidden[k];
        for d in discs {
            let (dx, dy) = (p[0] - d[0], p[1] - d[1]);
            let r2 = dx * dx + dy * dy;
            if r2 < d[3] {
                s = s.max(d[2] - r2.sqrt());
            }
        }
        s
    }

    /// The time step: the CFL number `cfl` of the fastest node at any frame, where a
    /// characteristic moves by `V n + c`.
    pub fn time_step(&self, cfl: f64) -> f64 {
        let [hx, hy] = self.lattice.h;
        let normal = self.speed * (1.0 / (hx * hx) + 1.0 / (hy * hy)).sqrt();
        let n = self.lattice.nodes() * self.step_frames;
        let advect = self.cu[..n]
            .iter()
            .zip(&self.cv[..n])
            .map(|(u, v)| u.abs() / hx + v.abs() / hy)
            .fold(0.0, f64::max);
        cfl / (normal + advect)
    }

    /// The first front, at `t0`: the disc the vehicle reaches in `t0` in the current at S
    /// (taken at `t0 / 2`), its edge `r0 = V t0` from its centre `S + c t0`. Close to S the
    /// current is uniform to first order, so this is the reachable set to `O(t0^2)`; it
    /// replaces the point source, whose cone no stencil resolves.
    pub fn initial_front(&self, field: &dyn CurrentField, cell_size_m: f64, t0: f64) -> Vec<f64> {
        let c = self.start_current(field, cell_size_m, t0);
        let centre = [self.start[0] + c[0] * t0, self.start[1] + c[1] * t0];
        let r0 = self.speed * t0;
        let l = self.lattice;
        let mut phi = Vec::with_capacity(l.nodes());
        for j in 0..l.ny {
            for i in 0..l.nx {
                let p = l.position(i, j);
                let k = j * l.nx + i;
                let d = (p[0] - centre[0]).hypot(p[1] - centre[1]) - r0;
                phi.push(d.max(self.forbidden_at(k, p, t0)));
            }
        }
        phi
    }

    /// The current at S at `t0 / 2`, cells/s (0 where S's current is undefined).
    pub fn start_current(&self, field: &dyn CurrentField, cell_size_m: f64, t0: f64) -> [f64; 2] {
        let c = field.velocity(0.5 * t0, self.start);
        if c[0].is_finite() && c[1].is_finite() {
            [c[0] / cell_size_m, c[1] / cell_size_m]
        } else {
            [0.0, 0.0]
        }
    }
}

/// How many of `g`'s frames a plan on `scenario` reads when it reads to the bound on the
/// arrival: the reader's own rule (`netcdf::frame_span`: up to the first frame past
/// `L / (V - c)`, `c` the fastest node of the frames so far plus the vortices' and
/// background's bound), on the frames held.
fn frames_to_arrival_bound(scenario: &Scenario, g: &crate::model::field::grid::Grid) -> usize {
    use crate::model::field::netcdf::{ArrivalBound, frame_span, peak_speed};
    let bound = ArrivalBound {
        length_m: crate::model::reach::arrival_bound_m(
            scenario.path.control_points,
            scenario.domain.diagonal_m(),
        ),
        speed_mps: scenario.speed_mps - scenario.current.speed_bound_mps(),
    };
    let per = g.u.len() / g.frames().max(1);
    let frame = |k: usize| k * per..(k + 1) * per;
    frame_span(&g.times_s, Some(bound), |k| {
        Ok(peak_speed(&g.u[frame(k)], &g.v[frame(k)]))
    })
    .map_or(g.frames(), |span| span.end)
}

/// The Euclidean distance (cells) from every node to the nearest node where `mask == to`
/// (infinite where there is none): Felzenszwalb and Huttenlocher's two passes of the exact
/// 1-D squared distance transform, columns then rows.
fn distance_to(mask: &[bool], l: Lattice, to: bool) -> Vec<f64> {
    const FAR: f64 = 1e30;
    let mut d2: Vec<f64> = mask
        .iter()
        .map(|&m| if m == to { 0.0 } else { FAR })
        .collect();
    let mut line = Vec::new();
    let mut out = Vec::new();
    for i in 0..l.nx {
        line.clear();
        line.extend((0..l.ny).map(|j| d2[j * l.nx + i]));
        transform_1d(&line, l.h[1], &mut out);
        for j in 0..l.ny {
            d2[j * l.nx + i] = out[j];
        }
    }
    for j in 0..l.ny {
        line.clear();
        line.extend_from_slice(&d2[j * l.nx..(j + 1) * l.nx]);
        transform_1d(&line, l.h[0], &mut out);
        d2[j * l.nx..(j + 1) * l.nx].copy_from_slice(&out);
    }
    d2.into_iter()
        .map(|s| if s >= FAR { f64::INFINITY } else { s.sqrt() })
        .collect()
}

/// `out[q] = min_p (h (q - p))^2 + f[p]`: the lower envelope of parabolas.
fn transform_1d(f: &[f64], h: f64, out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, 0.0);
    let h2 = h * h;
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f64; n + 1];
    let mut k = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let meet = |q: usize, p: usize| {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] / h2 + qf * qf) - (f[p] / h2 + pf * pf)) / (2.0 * (qf - pf))
    };
    for q in 1..n {
        let mut s = meet(q, v[k]);
        while s <= z[k] {
            k -= 1;
            s = meet(q, v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f64::INFINITY;
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let dq = (q as f64 - v[k] as f64) * h;
        *o = dq * dq + f[v[k]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_transform_is_euclidean() {
        let l = Lattice {
            nx: 7,
            ny: 5,
            h: [0.5, 1.0],
        };
        let mut mask = vec![false; l.nodes()];
        mask[2 * l.nx + 1] = true;
        let d = distance_to(&mask, l, true);
        // Node (5, 4) from (1, 2): dx = 4 * 0.5 = 2, dy = 2 * 1 = 2.
        assert!((d[4 * l.nx + 5] - 8f64.sqrt()).abs() < 1e-12);
        assert_eq!(d[2 * l.nx + 1], 0.0);
        assert!(distance_to(&vec![false; l.nodes()], l, true)[0].is_infinite());
    }

    #[test]
    fn the_lattice_covers_the_domain_with_whole_intervals() {
        let l = Lattice::new(100.0, 80.0, 0.3);
        assert_eq!((l.nx, l.ny), (334 + 1 + 6, 267 + 1 + 6));
        assert_eq!(l.position(GHOST, GHOST), [0.0, 0.0]);
        let far = l.position(l.nx - 1 - GHOST, l.ny - 1 - GHOST);
        assert!((far[0] - 100.0).abs() < 1e-12 && (far[1] - 80.0).abs() < 1e-12);
        let (i, fx, j, fy) = l.locate([50.0, 40.0]);
        let p = l.position(i, j);
        assert!((p[0] + fx * l.h[0] - 50.0).abs() < 1e-12);
        assert!((p[1] + fy * l.h[1] - 40.0).abs() < 1e-12);
    }
}
