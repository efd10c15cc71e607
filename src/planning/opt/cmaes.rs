//! CMA-ES, the covariance matrix adaptation evolution strategy (Hansen, "The CMA Evolution
//! Strategy: A Tutorial", 2016, its default parameters), beyond MODEL.md: a third optimizer
//! for `--algo cmaes`, and the local search the budgeted search uses to polish candidates
//! that lie against an obstacle ([`super::polish`]).
//!
//! Why it is here: the best paths graze the obstacles' discs, where the cost jumps to `+inf`.
//! A finite-difference gradient there points into the disc, so L-BFGS stops on the boundary
//! short of the optimum; GA's and QPSO's random moves slide along it only slowly. CMA-ES
//! ranks samples and learns the shape of the feasible side (its covariance turns to lie
//! along the boundary), and infeasible samples just rank last.
//!
//! It works on the free genes scaled to `[0, 1]` by the scheme's bounds. A sample outside
//! the box is moved onto it before it is costed and the update uses the moved sample (so
//! the mean stays in the box); a seeded individual is clipped to a Mahalanobis length the
//! distribution could have drawn (the tutorial's rule for injected solutions).

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{PlanError, Solver};
use crate::model::schemes::{Encoding, UnitBox};
use crate::model::setting::require;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmaesParams {
    /// The initial step size, in units of each gene's range.
    pub sigma0: f64,
}

impl Default for CmaesParams {
    fn default() -> Self {
        // A third of the box: the tutorial's advice for a search over all of it.
        CmaesParams { sigma0: 0.3 }
    }
}

impl CmaesParams {
    pub fn validate(&self) -> Result<(), PlanError> {
        let s = self.sigma0;
        require(
            s.is_finite() && s > 0.0 && s <= 1.0,
            "sigma0",
            "a number in (0, 1]",
            s,
        )?;
        Ok(())
    }
}

/// The strategy's constants for `n` free genes and `lambda` samples a generation.
struct Constants {
    mu: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Constants {
        let nf = n as f64;
        let mu = (lambda / 2).max(1);
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .map(|w| w.max(0.0))
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = if sum > 0.0 {
            raw.iter().map(|w| w / sum).collect()
        } else {
            vec![1.0 / mu as f64; mu]
        };
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Constants {
            mu,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
        }
    }
}

pub struct Cmaes {
    enc: Encoding,
    lambda: usize,
    rng: ChaCha8Rng,
    /// Where the strategy works: the free genes in `[0, 1]`.
    unit: UnitBox,
    k: Constants,
    /// Mean, step size, covariance and its eigendecomposition `C = B diag(d^2) B^T`, in
    /// `[0, 1]` units.
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    pc: DVector<f64>,
    ps: DVector<f64>,
    /// Generations since the last eigendecomposition, and how many may pass between two.
    since_eigen: usize,
    eigen_every: usize,
    generation: usize,
    /// The current population, full gene vectors, `lambda x 2m`.
    x: Vec<f64>,
    /// Before the first update: a seed in individual 0 becomes the mean (a run asked to
    /// refine a path searches around it).
    started: bool,
    /// Scratch: sample order by cost, and the samples' steps `(u - mean) / sigma`.
    order: Vec<usize>,
    y: Vec<DVector<f64>>,
    z: DVector<f64>,
    t2: DVector<f64>,
}

impl Cmaes {
    /// A search over the whole box: the mean drawn uniformly in it, step `params.sigma0`.
    pub fn new(enc: Encoding, lambda: usize, params: CmaesParams, mut rng: ChaCha8Rng) -> Cmaes {
        let mut start = vec![0.0; enc.genes()];
        enc.random_genes(&mut rng, &mut start);
        Cmaes::around(enc, lambda, &start, params.sigma0, rng)
    }

    /// A local search around `genes` with step `sigma` (units of each gene's range).
    pub fn local(
        enc: Encoding,
        lambda: usize,
        genes: &[f64],
        sigma: f64,
        rng: ChaCha8Rng,
    ) -> Cmaes {
        let mut c = Cmaes::around(enc, lambda, genes, sigma, rng);
        c.started = true;
        c
    }

    fn around(enc: Encoding, lambda: usize, genes: &[f64], sigma: f64, rng: ChaCha8Rng) -> Cmaes {
        let unit = enc.unit_box();
        let n = unit.len();
        let k = Constants::new(n.max(1), lambda);
        let eigen_every =
            ((lambda as f64 / ((k.c1 + k.cmu) * n.max(1) as f64 * 10.0)).ceil() as usize).max(1);
        let mut c = Cmaes {
            mean: DVector::zeros(n),
            sigma,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            since_eigen: 0,
            eigen_every,
            generation: 0,
            x: Vec::new(),
            started: false,
            order: (0..lambda).collect(),
            y: vec![DVector::zeros(n); lambda],
            z: DVector::zeros(n),
            t2: DVector::zeros(n),
            unit,
            k,
            lambda,
            rng,
            enc,
        };
        c.mean = c.to_u(genes);
        // Fixed genes (CC's radii) stay at their value in every sample.
        c.x = genes.repeat(lambda);
        c.sample();
        c
    }

    /// The free genes of `genes` in `[0, 1]`.
    fn to_u(&self, genes: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.unit.len(), self.unit.to_unit(genes))
    }

    /// Draws the next population: `mean + sigma B D z`, moved into the box (in the
    /// scratch vectors: nothing is allocated per sample).
    fn sample(&mut self) {
        for i in 0..self.lambda {
            for (z, d) in self.z.iter_mut().zip(self.d.iter()) {
                let g: f64 = StandardNormal.sample(&mut self.rng);
                *z = g * d;
            }
            self.t2.gemv(1.0, &self.b, &self.z, 0.0);
            let n2 = self.enc.genes();
            let row = &mut self.x[i * n2..(i + 1) * n2];
            let sigma = self.sigma;
            let steps = self.t2.iter().zip(self.mean.iter());
            self.unit.set_genes(steps.map(|(s, m)| m + s * sigma), row);
        }
    }

    /// `|C^{-1/2} v|`, through the scratch vectors.
    fn mahalanobis(&mut self, v: &DVector<f64>) -> f64 {
        self.t2.gemv_tr(1.0, &self.b, v, 0.0);
        self.t2.component_div_assign(&self.d);
        self.t2.norm()
    }

    /// `C^{-1/2} v`.
    fn inv_sqrt(&self, v: &DVector<f64>) -> DVector<f64> {
        let t = self.b.transpose() * v;
        let t = t.component_div(&self.d);
        &self.b * t
    }

    /// The step size now, in units of each gene's range (for tests and diagnostics).
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The largest standard deviation of the distribution along any axis, in units of the
    /// genes' ranges: once it is tiny, further samples are the mean's rounding.
    pub fn spread(&self) -> f64 {
        self.sigma * self.d.max()
    }
}

impl Solver for Cmaes {
    fn genes(&self) -> &[f64] {
        &self.x
    }

    fn seed(&mut self, index: usize, genes: &[f64]) {
        if index >= self.lambda {
            return;
        }
        let n2 = self.enc.genes();
        self.x[index * n2..(index + 1) * n2].copy_from_slice(genes);
        if index == 0 && !self.started {
            self.mean = self.to_u(genes);
        }
    }

    fn advance(&mut self, costs: &[f64], _t: usize, _g: usize) {
        self.started = true;
        let n = self.unit.len();
        if n == 0 {
            return;
        }
        let n2 = self.enc.genes();
        // Each sample's step from the mean, clipped to a length the distribution could
        // have drawn (a seeded or box-moved sample may lie far out).
        let clip = (n as f64).sqrt() + 2.0 * n as f64 / (n as f64 + 2.0);
        for i in 0..self.lambda {
            let mut y = std::mem::take(&mut self.y[i]);
            let row = &self.x[i * n2..(i + 1) * n2];
            for ((yj, u), m) in y
                .iter_mut()
                .zip(self.unit.to_unit(row))
                .zip(self.mean.iter())
            {
                *yj = (u - m) / self.sigma;
            }
            let len = self.mahalanobis(&y);
            if len > clip {
                y *= clip / len;
            }
            self.y[i] = y;
        }
        self.order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
        let k = &self.k;
        let mut yw = DVector::zeros(n);
        for (w, &i) in k.weights.iter().zip(&self.order) {
            yw += &self.y[i] * *w;
        }
        self.mean = (&self.mean + &yw * self.sigma).map(|v: f64| v.clamp(0.0, 1.0));
        let cs = k.cs;
        self.ps = &self.ps * (1.0 - cs) + self.inv_sqrt(&yw) * (cs * (2.0 - cs) * k.mueff).sqrt();
        self.generation += 1;
        let ps_norm = self.ps.norm();
        let hsig = ps_norm / (1.0 - (1.0 - cs).powi(2 * self.generation as i32)).sqrt() / k.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        let cc = k.cc;
        self.pc = &self.pc * (1.0 - cc) + &yw * (h * (cc * (2.0 - cc) * k.mueff).sqrt());
        let decay = 1.0 - k.c1 - k.cmu + (1.0 - h) * k.c1 * cc * (2.0 - cc);
        self.c *= decay;
        self.c.ger(k.c1, &self.pc, &self.pc, 1.0);
        for (w, &i) in k.weights.iter().zip(&self.order).take(k.mu) {
            let y = &self.y[i];
            self.c.ger(k.cmu * w, y, y, 1.0);
        }
        self.sigma =
            (self.sigma * ((cs / k.damps) * (ps_norm / k.chi_n - 1.0)).exp()).clamp(1e-300, 1.0);
        self.since_eigen += 1;
        if self.since_eigen >= self.eigen_every {
            self.since_eigen = 0;
            // Symmetrised against rounding, then B and D; a non-finite matrix (it cannot
            // arise from finite samples) keeps the previous ones.
            let c = (&self.c + self.c.transpose()) * 0.5;
            if c.iter().all(|v| v.is_finite()) {
                let e = SymmetricEigen::new(c.clone());
                self.c = c;
                self.b = e.eigenvectors;
                self.d = e.eigenvalues.map(|v: f64| v.max(1e-300).sqrt());
            }
        }
        self.sample();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The sphere `sum (u - 0.3)^2` over the free genes of an open scenario's encoding.
    fn sphere(enc: &Encoding, genes: &[f64]) -> f64 {
        enc.unit_box()
            .to_unit(genes)
            .map(|u| (u - 0.3).powi(2))
            .sum()
    }

    fn run(c: &mut Cmaes, enc: &Encoding, generations: usize) -> f64 {
        let n2 = enc.genes();
        let mut best = f64::INFINITY;
        for t in 1..=generations {
            let costs: Vec<f64> = c.genes().chunks(n2).map(|g| sphere(enc, g)).collect();
            best = costs.iter().copied().fold(best, f64::min);
            c.advance(&costs, t, generations);
        }
        best
    }

    #[test]
    fn converges_on_a_sphere_and_shrinks_its_step() {
        let s = crate::testkit::open_scenario(4);
        let enc = Encoding::new(&s, crate::model::schemes::Scheme::Fs).unwrap();
        let mut c = Cmaes::new(
            enc.clone(),
            12,
            CmaesParams::default(),
            ChaCha8Rng::seed_from_u64(1),
        );
        let best = run(&mut c, &enc, 300);
        assert!(best < 1e-10, "best {best}");
        assert!(c.sigma() < 1e-4, "sigma {}", c.sigma());
    }

    #[test]
    fn infeasible_samples_rank_last_and_the_search_stays_in_the_box() {
        // Half the space (the first gene's upper half) is infeasible: the optimum 0.3 lies
        // in the feasible half, and every sample stays within the bounds.
        let s = crate::testkit::open_scenario(2);
        let enc = Encoding::new(&s, crate::model::schemes::Scheme::Fs).unwrap();
        let mut c = Cmaes::new(
            enc.clone(),
            10,
            CmaesParams::default(),
            ChaCha8Rng::seed_from_u64(3),
        );
        let n2 = enc.genes();
        let mut best = f64::INFINITY;
        for t in 1..=200 {
            let costs: Vec<f64> = c
                .genes()
                .chunks(n2)
                .map(|g| {
                    for ((x, lo), hi) in g.iter().zip(&enc.lo).zip(&enc.hi) {
                        assert!(x >= lo && x <= hi);
                    }
                    let u0 = (g[0] - enc.lo[0]) / (enc.hi[0] - enc.lo[0]);
                    if u0 > 0.5 {
                        f64::INFINITY
                    } else {
                        sphere(&enc, g)
                    }
                })
                .collect();
            best = costs.iter().copied().fold(best, f64::min);
            c.advance(&costs, t, 200);
        }
        assert!(best < 1e-8, "best {best}");
    }

    #[test]
    fn a_local_search_starts_at_its_point_and_a_seed_becomes_the_mean() {
        let s = crate::testkit::open_scenario(2);
        let enc = Encoding::new(&s, crate::model::schemes::Scheme::Asd { per_annulus: 1 }).unwrap();
        let at: Vec<f64> = (0..enc.genes())
            .map(|d| 0.5 * (enc.lo[d] + enc.hi[d]))
            .collect();
        let c = Cmaes::local(enc.clone(), 8, &at, 1e-6, ChaCha8Rng::seed_from_u64(0));
        for g in c.genes().chunks(enc.genes()) {
            for d in 0..enc.genes() {
                assert!((g[d] - at[d]).abs() <= 1e-4 * (enc.hi[d] - enc.lo[d]).max(1.0));
            }
        }
        let mut c = Cmaes::new(
            enc.clone(),
            8,
            CmaesParams::default(),
            ChaCha8Rng::seed_from_u64(0),
        );
        c.seed(0, &at);
        assert!((&c.mean - c.to_u(&at)).norm() < 1e-12);
    }

    #[test]
    fn the_same_seed_gives_the_same_samples() {
        let s = crate::testkit::open_scenario(3);
        let enc = Encoding::new(&s, crate::model::schemes::Scheme::Cc).unwrap();
        let mk = || {
            let mut c = Cmaes::new(
                enc.clone(),
                9,
                CmaesParams::default(),
                ChaCha8Rng::seed_from_u64(7),
            );
            run(&mut c, &enc, 20);
            c.genes().to_vec()
        };
        let (a, b) = (mk(), mk());
        assert_eq!(a, b);
        // CC's radii stay fixed.
        for g in a.chunks(enc.genes()) {
            for d in (0..enc.genes()).filter(|&d| !enc.is_free(d)) {
                assert_eq!(g[d], enc.lo[d]);
            }
        }
    }
}
