//! Quantum-behaved particle swarm optimization (MODEL.md §9).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::{PlanError, Solver};
use crate::model::schemes::Encoding;
use crate::model::setting::require;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QpsoParams {
    /// `beta` at iteration 1; it falls linearly to `beta_end` at iteration `g`.
    pub beta_start: f64,
    pub beta_end: f64,
}

impl Default for QpsoParams {
    fn default() -> Self {
        QpsoParams {
            beta_start: 1.0,
            beta_end: 0.5,
        }
    }
}

impl QpsoParams {
    pub fn validate(&self) -> Result<(), PlanError> {
        for (key, x) in [("beta-start", self.beta_start), ("beta-end", self.beta_end)] {
            require(x.is_finite() && x > 0.0, key, "a finite number > 0", x)?;
        }
        Ok(())
    }

    /// `beta_t` for iteration `t` of `g` (1-based).
    pub fn beta(&self, t: usize, g: usize) -> f64 {
        if g <= 1 {
            return self.beta_start;
        }
        let f = (t.saturating_sub(1)) as f64 / (g - 1) as f64;
        self.beta_start + (self.beta_end - self.beta_start) * f
    }
}

pub struct Qpso {
    enc: Encoding,
    params: QpsoParams,
    rho: usize,
    rng: ChaCha8Rng,
    x: Vec<f64>,
    /// Personal bests and their costs.
    p: Vec<f64>,
    p_cost: Vec<f64>,
    /// Index of the global best among the personal bests.
    g_best: usize,
    mbest: Vec<f64>,
    /// Set once the initial population's costs have been absorbed.
    started: bool,
}

impl Qpso {
    pub fn new(enc: Encoding, rho: usize, params: QpsoParams, mut rng: ChaCha8Rng) -> Qpso {
        let n = enc.genes();
        let mut x = vec![0.0; rho * n];
        enc.random_genes(&mut rng, &mut x);
        Qpso {
            p: x.clone(),
            p_cost: vec![f64::INFINITY; rho],
            x,
            enc,
            params,
            rho,
            rng,
            g_best: 0,
            mbest: vec![0.0; n],
            started: false,
        }
    }

    /// Updates personal and global bests from the costs of the current positions.
    fn absorb(&mut self, costs: &[f64]) {
        let n = self.enc.genes();
        for (i, &c) in costs.iter().enumerate().take(self.rho) {
            if c < self.p_cost[i] || !self.started {
                self.p_cost[i] = c;
                self.p[i * n..(i + 1) * n].copy_from_slice(&self.x[i * n..(i + 1) * n]);
            }
        }
        self.started = true;
        for i in 0..self.rho {
            if self.p_cost[i] < self.p_cost[self.g_best] {
                self.g_best = i;
            }
        }
    }

    /// Moves every particle (Eqs. 22-24) and redraws the control points that left their
    /// bounds (Eq. 38).
    fn step(&mut self, beta: f64) {
        let n = self.enc.genes();
        // Summed particle by particle as Eq. 23 reads; the row-wise form lets the compiler
        // add a whole row at once (each gene's sum still in particle order).
        self.mbest.fill(0.0);
        for row in self.p.chunks_exact(n) {
            for (m, &x) in self.mbest.iter_mut().zip(row) {
                *m += x;
            }
        }
        for m in &mut self.mbest {
            *m /= self.rho as f64;
        }
        // Particle by particle, gene by gene: the random stream's order is the results'.
        let (enc, rng, mbest) = (&self.enc, &mut self.rng, &self.mbest);
        let best = &self.p[self.g_best * n..(self.g_best + 1) * n];
        for (x, p) in self.x.chunks_exact_mut(n).zip(self.p.chunks_exact(n)) {
            for d in 0..n {
                if !enc.is_free(d) {
                    continue;
                }
                let phi = rng.random::<f64>();
                // u in (0, 1], so ln(1/u) is finite.
                let u = 1.0 - rng.random::<f64>();
                let delta = phi * p[d] + (1.0 - phi) * best[d];
                let step = beta * (mbest[d] - x[d]).abs() * (1.0 / u).ln();
                x[d] = if rng.random::<bool>() {
                    delta + step
                } else {
                    delta - step
                };
            }
            // A control point with any gene out of bounds is drawn again whole.
            let dims = enc.dims;
            for j in 0..enc.m {
                let genes = dims * j..dims * (j + 1);
                let out = |d: usize| x[d] < enc.lo[d] || x[d] > enc.hi[d];
                if genes.clone().any(out) {
                    for d in genes {
                        x[d] = enc.draw_gene(d, rng);
                    }
                }
            }
        }
    }

    pub fn personal_best_costs(&self) -> &[f64] {
        &self.p_cost
    }
}

impl Solver for Qpso {
    fn genes(&self) -> &[f64] {
        &self.x
    }

    fn seed(&mut self, index: usize, genes: &[f64]) {
        let n = genes.len();
        self.x[index * n..(index + 1) * n].copy_from_slice(genes);
    }

    fn advance(&mut self, costs: &[f64], t: usize, g: usize) {
        self.absorb(costs);
        self.step(self.params.beta(t, g));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::schemes::Scheme;
    use crate::testkit::open_scenario;
    use rand::SeedableRng;

    #[test]
    fn beta_falls_linearly_from_one_to_a_half() {
        let p = QpsoParams::default();
        assert_eq!(p.beta(1, 100), 1.0);
        assert_eq!(p.beta(100, 100), 0.5);
        assert!((p.beta(34, 100) - 0.8333333333333334).abs() < 1e-15);
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // mirrors the solver's loops
    fn only_control_points_that_left_their_bounds_are_redrawn() {
        let s = open_scenario(6);
        let enc = Encoding::new(&s, Scheme::Asd { per_annulus: 1 }).unwrap();
        let mut q = Qpso::new(
            enc.clone(),
            30,
            QpsoParams::default(),
            ChaCha8Rng::seed_from_u64(5),
        );
        q.absorb(&[1.0; 30]);
        // Replay the move without the redraw, with the same random stream, and compare.
        let mut shadow = Qpso::new(
            enc.clone(),
            30,
            QpsoParams::default(),
            ChaCha8Rng::seed_from_u64(5),
        );
        shadow.absorb(&[1.0; 30]);
        q.step(1.0);
        let n = enc.genes();
        // Recompute the unconstrained move with the shadow's RNG.
        let mut moved = 0;
        let mut redrawn = 0;
        shadow.mbest.fill(0.0);
        for i in 0..30 {
            for d in 0..n {
                shadow.mbest[d] += shadow.p[i * n + d];
            }
        }
        for m in &mut shadow.mbest {
            *m /= 30.0;
        }
        for i in 0..30 {
            let row = i * n;
            let mut raw = vec![0.0; n];
            for d in 0..n {
                let phi = shadow.rng.random::<f64>();
                let u = 1.0 - shadow.rng.random::<f64>();
                let delta = phi * shadow.p[row + d] + (1.0 - phi) * shadow.p[d];
                let st = (shadow.mbest[d] - shadow.x[row + d]).abs() * (1.0 / u).ln();
                raw[d] = if shadow.rng.random::<bool>() {
                    delta + st
                } else {
                    delta - st
                };
            }
            for j in 0..enc.m {
                let inb = |d: usize| raw[d] >= enc.lo[d] && raw[d] <= enc.hi[d];
                let (a, b) = (q.x[row + 2 * j], q.x[row + 2 * j + 1]);
                if inb(2 * j) && inb(2 * j + 1) {
                    assert_eq!((a, b), (raw[2 * j], raw[2 * j + 1]), "kept point moved");
                    moved += 1;
                } else {
                    assert!(a >= enc.lo[2 * j] && a <= enc.hi[2 * j]);
                    assert!(b >= enc.lo[2 * j + 1] && b <= enc.hi[2 * j + 1]);
                    // Redraws consume the stream; replay them on the shadow too.
                    shadow.enc.draw_gene(2 * j, &mut shadow.rng);
                    shadow.enc.draw_gene(2 * j + 1, &mut shadow.rng);
                    redrawn += 1;
                }
            }
        }
        assert!(moved > 0 && redrawn > 0, "moved {moved}, redrawn {redrawn}");
    }

    #[test]
    fn personal_bests_update_only_on_strict_improvement() {
        let s = open_scenario(2);
        let enc = Encoding::new(&s, Scheme::Fs).unwrap();
        let mut q = Qpso::new(enc, 3, QpsoParams::default(), ChaCha8Rng::seed_from_u64(2));
        q.absorb(&[5.0, 4.0, f64::INFINITY]);
        assert_eq!(q.g_best, 1);
        let p0 = q.p.clone();
        q.step(1.0);
        q.absorb(&[5.0, 3.0, 7.0]);
        assert_eq!(q.personal_best_costs(), &[5.0, 3.0, 7.0]);
        assert_eq!(&q.p[..4], &p0[..4], "equal cost keeps the old best");
        assert_eq!(q.g_best, 1);
    }
}
