//! Genetic algorithm (MODEL.md §8), with the MATLAB `ga` defaults the paper relied on:
//! elitism, roulette selection on `1 / F`, heuristic crossover and uniform mutation.

use rand::{Rng, RngExt};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{PlanError, Solver};
use crate::model::schemes::Encoding;
use crate::model::setting::require;

/// How parents are weighted on the roulette wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Selection {
    /// Weight `1 / F` (MODEL.md §8, the default). With costs within a few percent of each
    /// other this is nearly uniform, so selection pressure is weak.
    InverseCost,
    /// Weight `1 / sqrt(rank)` by cost (MATLAB's `fitscalingrank`, the scaling `ga`
    /// actually applies by default); infinite costs still weigh 0. Beyond MODEL.md.
    Rank,
}

impl Selection {
    /// The `--selection` value, as recorded in `result.json`.
    pub fn name(&self) -> &'static str {
        match self {
            Selection::InverseCost => "inverse-cost",
            Selection::Rank => "rank",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaParams {
    /// Fraction of elites, `n_e = ceil(elite_fraction rho)`.
    pub elite_fraction: f64,
    /// Fraction of the non-elites made by crossover.
    pub crossover_fraction: f64,
    /// Heuristic crossover ratio `R`.
    pub ratio: f64,
    /// Per-gene mutation probability.
    pub mutation_rate: f64,
    pub selection: Selection,
}

impl Default for GaParams {
    fn default() -> Self {
        GaParams {
            elite_fraction: 0.05,
            crossover_fraction: 0.8,
            ratio: 1.2,
            mutation_rate: 0.01,
            selection: Selection::InverseCost,
        }
    }
}

impl GaParams {
    pub fn validate(&self) -> Result<(), PlanError> {
        for (key, x) in [
            ("elite-fraction", self.elite_fraction),
            ("crossover-fraction", self.crossover_fraction),
            ("mutation-rate", self.mutation_rate),
        ] {
            require((0.0..=1.0).contains(&x), key, "a number in [0, 1]", x)?;
        }
        let r = self.ratio;
        require(
            r.is_finite() && r >= 0.0,
            "ratio",
            "a finite number >= 0",
            r,
        )?;
        Ok(())
    }

    /// `(n_e, n_x)`: elites and crossover children in a population of `rho`.
    pub fn split(&self, rho: usize) -> (usize, usize) {
        let n_e = ((self.elite_fraction * rho as f64).ceil() as usize).min(rho);
        let n_x = (self.crossover_fraction * (rho - n_e) as f64).round() as usize;
        (n_e, n_x)
    }
}

pub struct Ga {
    enc: Encoding,
    params: GaParams,
    rho: usize,
    rng: ChaCha8Rng,
    genes: Vec<f64>,
    next: Vec<f64>,
    order: Vec<usize>,
    keyed: Vec<(f64, usize)>,
    wheel: Vec<f64>,
    /// Two roulette draws per non-elite child (the second unused by mutation).
    picks: Vec<Pick>,
}

/// A roulette draw, taken from the random stream before the children are built.
#[derive(Debug, Clone, Copy)]
enum Pick {
    /// A point on the weighted wheel, `u * total`.
    Spin(f64),
    /// An index drawn uniformly (the wheel weighs nothing).
    Uniform(usize),
}

/// Children per rayon task: enough to amortise the task, few enough to share out.
const CHILDREN_PER_TASK: usize = 256;

impl Ga {
    pub fn new(enc: Encoding, rho: usize, params: GaParams, mut rng: ChaCha8Rng) -> Ga {
        let mut genes = vec![0.0; rho * enc.genes()];
        enc.random_genes(&mut rng, &mut genes);
        Ga {
            next: genes.clone(),
            enc,
            params,
            rho,
            rng,
            genes,
            order: (0..rho).collect(),
            keyed: Vec::with_capacity(rho),
            wheel: vec![0.0; rho],
            picks: Vec::with_capacity(2 * rho),
        }
    }

    /// Draws a roulette spin on the cumulative weights in `wheel` (uniform if they are all
    /// 0); [`Ga::resolve`] turns it into the individual.
    fn draw(wheel: &[f64], rng: &mut impl Rng) -> Pick {
        // Settings validation requires a population of at least 2: the wheel is never empty.
        let total = *wheel.last().expect("non-empty population");
        if total <= 0.0 || !total.is_finite() {
            Pick::Uniform(rng.random_range(0..wheel.len()))
        } else {
            Pick::Spin(rng.random::<f64>() * total)
        }
    }

    fn resolve(wheel: &[f64], pick: Pick) -> usize {
        match pick {
            Pick::Spin(r) => wheel.partition_point(|&c| c <= r).min(wheel.len() - 1),
            Pick::Uniform(i) => i,
        }
    }

    /// Roulette draw on the cumulative weights in `wheel`.
    #[cfg(test)]
    fn select(wheel: &[f64], rng: &mut impl Rng) -> usize {
        Ga::resolve(wheel, Ga::draw(wheel, rng))
    }
}

impl Solver for Ga {
    fn genes(&self) -> &[f64] {
        &self.genes
    }

    fn seed(&mut self, index: usize, genes: &[f64]) {
        let n = genes.len();
        self.genes[index * n..(index + 1) * n].copy_from_slice(genes);
    }

    fn advance(&mut self, costs: &[f64], _t: usize, _g: usize) {
        let n = self.enc.genes();
        let (n_e, n_x) = self.params.split(self.rho);
        // Elites: the n_e lowest costs, ties broken by index so the order is deterministic.
        // A total order, so the parallel (unstable) sort's result is the one any sort gives;
        // it sorts (cost, index) pairs, not indices into the costs, to stay in cache.
        self.keyed.clear();
        self.keyed.extend(costs.iter().copied().zip(0..));
        self.keyed
            .par_sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (o, &(_, i)) in self.order.iter_mut().zip(&self.keyed) {
            *o = i;
        }
        match self.params.selection {
            Selection::InverseCost => {
                for (w, &c) in self.wheel.iter_mut().zip(costs) {
                    *w = if c.is_finite() && c > 0.0 {
                        1.0 / c
                    } else {
                        0.0
                    };
                }
            }
            Selection::Rank => {
                for (rank, &i) in self.order.iter().enumerate() {
                    let finite = costs[i].is_finite();
                    self.wheel[i] = if finite {
                        1.0 / ((rank + 1) as f64).sqrt()
                    } else {
                        0.0
                    };
                }
            }
        }
        let mut acc = 0.0;
        for w in &mut self.wheel {
            acc += *w;
            *w = acc;
        }
        let (genes, next, rng) = (&self.genes, &mut self.next, &mut self.rng);
        for (k, &i) in self.order[..n_e].iter().enumerate() {
            next[k * n..(k + 1) * n].copy_from_slice(&genes[i * n..(i + 1) * n]);
        }
        // Two passes, so that the random stream is read in one order whatever the threads:
        // first every draw, in child order (the mutated genes go straight into `next`, the
        // genes a mutant inherits are marked NaN); then, in parallel, the wheel searches,
        // the crossovers and the inherited genes, which need no randomness.
        let wheel = &self.wheel;
        self.picks.clear();
        for k in n_e..self.rho {
            self.picks.push(Ga::draw(wheel, rng));
            if k < n_e + n_x {
                self.picks.push(Ga::draw(wheel, rng));
            } else {
                self.picks.push(Pick::Uniform(0));
                for (d, x) in next[k * n..(k + 1) * n].iter_mut().enumerate() {
                    *x = if rng.random::<f64>() < self.params.mutation_rate {
                        self.enc.draw_gene(d, rng)
                    } else {
                        f64::NAN
                    };
                }
            }
        }
        let (enc, ratio) = (&self.enc, self.params.ratio);
        next[n_e * n..]
            .par_chunks_mut(n)
            .zip(self.picks.par_chunks(2))
            .enumerate()
            .with_min_len(CHILDREN_PER_TASK)
            .for_each(|(j, (child, pick))| {
                if n_e + j < n_e + n_x {
                    let a = Ga::resolve(wheel, pick[0]);
                    let b = Ga::resolve(wheel, pick[1]);
                    let (best, worst) = if costs[a] <= costs[b] { (a, b) } else { (b, a) };
                    for (d, x) in child.iter_mut().enumerate() {
                        let (bv, wv) = (genes[best * n + d], genes[worst * n + d]);
                        *x = (wv + ratio * (bv - wv)).clamp(enc.lo[d], enc.hi[d]);
                    }
                } else {
                    let p = Ga::resolve(wheel, pick[0]);
                    for (x, &g) in child.iter_mut().zip(&genes[p * n..(p + 1) * n]) {
                        if x.is_nan() {
                            *x = g;
                        }
                    }
                }
            });
        std::mem::swap(&mut self.genes, &mut self.next);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::schemes::Scheme;
    use crate::testkit::open_scenario;
    use rand::SeedableRng;

    #[test]
    fn split_matches_the_model() {
        // rho = 200: n_e = ceil(10) = 10, n_x = round(0.8 * 190) = 152.
        assert_eq!(GaParams::default().split(200), (10, 152));
        // rho = 7: n_e = ceil(0.35) = 1, n_x = round(4.8) = 5.
        assert_eq!(GaParams::default().split(7), (1, 5));
    }

    #[test]
    fn roulette_favours_low_costs_and_falls_back_to_uniform() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        // Weights 1/1, 1/3 and 0 (infinite cost): probabilities 3/4, 1/4, 0.
        let wheel = [1.0, 1.0 + 1.0 / 3.0, 1.0 + 1.0 / 3.0];
        let mut hits = [0usize; 3];
        for _ in 0..40_000 {
            hits[Ga::select(&wheel, &mut rng)] += 1;
        }
        assert_eq!(hits[2], 0);
        assert!((hits[0] as f64 / 40_000.0 - 0.75).abs() < 0.01, "{hits:?}");
        let zero = [0.0, 0.0, 0.0];
        let mut seen = [false; 3];
        for _ in 0..100 {
            seen[Ga::select(&zero, &mut rng)] = true;
        }
        assert_eq!(seen, [true; 3]);
    }

    #[test]
    fn rank_selection_weighs_by_inverse_square_root_of_rank() {
        let s = open_scenario(1);
        let enc = Encoding::new(&s, Scheme::Fs).unwrap();
        let params = GaParams {
            selection: Selection::Rank,
            ..GaParams::default()
        };
        let mut ga = Ga::new(enc, 4, params, ChaCha8Rng::seed_from_u64(0));
        ga.advance(&[3.0, 1.0, 2.0, f64::INFINITY], 1, 10);
        // Ranks 3, 1, 2 and weight 0: cumulative 1/sqrt(3), +1, +1/sqrt(2), +0.
        let w = [1.0 / 3f64.sqrt(), 1.0, 1.0 / 2f64.sqrt()];
        let want = [w[0], w[0] + w[1], w[0] + w[1] + w[2], w[0] + w[1] + w[2]];
        for (a, b) in ga.wheel.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{:?}", ga.wheel);
        }
        // Inverse cost: 1/3, 1, 1/2, 0.
        let mut ga2 = Ga::new(
            ga.enc.clone(),
            4,
            GaParams::default(),
            ChaCha8Rng::seed_from_u64(0),
        );
        ga2.advance(&[3.0, 1.0, 2.0, f64::INFINITY], 1, 10);
        assert!((ga2.wheel[3] - (1.0 / 3.0 + 1.0 + 0.5)).abs() < 1e-15);
    }

    #[test]
    fn elites_survive_unchanged_in_cost_order() {
        let s = open_scenario(4);
        let enc = Encoding::new(&s, Scheme::Fs).unwrap();
        let mut ga = Ga::new(enc, 40, GaParams::default(), ChaCha8Rng::seed_from_u64(3));
        let before = ga.genes().to_vec();
        let costs: Vec<f64> = (0..40).map(|i| 1000.0 + ((i * 17) % 40) as f64).collect();
        ga.advance(&costs, 1, 10);
        // n_e = 2: the individuals with costs 1000 (i = 0) and 1001 (i = 33: 33 * 17 = 561).
        let n = 8;
        assert_eq!(&ga.genes()[..n], &before[..n]);
        assert_eq!(&ga.genes()[n..2 * n], &before[33 * n..34 * n]);
    }

    #[test]
    fn heuristic_crossover_extrapolates_past_the_better_parent() {
        // With a population of two equal-cost parents, every crossover child is
        // w + 1.2 (b - w), clamped; check one gene by hand.
        let s = open_scenario(1);
        let enc = Encoding::new(&s, Scheme::Fs).unwrap();
        let params = GaParams {
            elite_fraction: 0.0,
            crossover_fraction: 1.0,
            ..GaParams::default()
        };
        let mut ga = Ga::new(enc, 2, params, ChaCha8Rng::seed_from_u64(0));
        ga.genes = vec![10_000.0, 0.5, 20_000.0, 0.7];
        // Parent 0 is better (cost 1 < 2).
        ga.advance(&[1.0, 2.0], 1, 10);
        for c in ga.genes().chunks(2) {
            let same = c == [10_000.0, 0.5] || c == [20_000.0, 0.7];
            let cross = (c[0] - 8_000.0).abs() < 1e-9 && (c[1] - 0.46).abs() < 1e-12;
            assert!(same || cross, "{c:?}");
        }
    }
}
