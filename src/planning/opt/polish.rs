//! A local polish of one candidate: L-BFGS over its free genes, scaled to `[0, 1]` by the
//! scheme's bounds and kept inside them by projection, costed through the same
//! [`Evaluator`] as the population (so it runs on the GPU too and every evaluation counts).
//!
//! Gradients are forward differences (backward at an upper bound), one batch of `n` paths;
//! a gene whose probe makes the path infeasible (it would touch an obstacle) is held for
//! that step. Each step tries [`TRIALS`] lengths along the direction in one batch and keeps
//! the best, so a step costs `n + TRIALS` evaluations. GA and QPSO stop near an optimum but
//! not at it (their moves are random); this takes the rest. Where the optimum lies against
//! an obstacle, L-BFGS stops on the boundary; [`refine`], what the search runs, goes on from
//! there with a local CMA-ES ([`polish_cmaes`]).

use std::ops::ControlFlow;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::cmaes::Cmaes;
use super::{PlanError, Solver};
use crate::evaluation::{Evaluation, Evaluator};
use crate::model::schemes::{Encoding, UnitBox};
use crate::planning::lbfgs::{direction, dot};

/// Step lengths tried per iteration, each half the one before.
pub const TRIALS: usize = 8;
/// Forward-difference step, in units of a gene's range.
const FD_STEP: f64 = 1e-6;
/// Pairs kept by the L-BFGS memory.
const MEMORY: usize = 8;

/// What a polish found and spent.
pub struct Polished {
    pub genes: Vec<f64>,
    pub best: Evaluation,
    pub evaluations: u64,
    pub iterations: usize,
}

/// The free genes in `[0, 1]` and back, and batches of candidates costed in one call.
struct Space<'a> {
    enc: &'a Encoding,
    unit: UnitBox,
    genes: Vec<f64>,
    points: Vec<f64>,
    evals: Vec<Evaluation>,
    used: u64,
}

impl Space<'_> {
    fn to_u(&self, g: &[f64]) -> Vec<f64> {
        self.unit.to_unit(g).collect()
    }

    /// Costs the candidates `rows` (free genes in `[0, 1]`; the fixed ones from `base`).
    fn cost(
        &mut self,
        base: &[f64],
        rows: &[Vec<f64>],
        ev: &mut dyn Evaluator,
    ) -> Result<Vec<(Evaluation, Vec<f64>)>, PlanError> {
        let m2 = self.enc.genes();
        let k = rows.len();
        self.genes.resize(k * m2, 0.0);
        self.points.resize(k * m2, 0.0);
        self.evals.resize(k, Evaluation::UNEVALUATED);
        for (r, row) in rows.iter().enumerate() {
            let g = &mut self.genes[r * m2..(r + 1) * m2];
            g.copy_from_slice(base);
            self.unit.set_genes(row.iter().copied(), g);
        }
        self.enc.to_points(&self.genes, &mut self.points);
        ev.evaluate(&self.points, &mut self.evals)?;
        self.used += k as u64;
        Ok((0..k)
            .map(|r| (self.evals[r], self.genes[r * m2..(r + 1) * m2].to_vec()))
            .collect())
    }

    /// The forward-difference gradient at `u` (cost `f`), with `base` the genes there.
    fn gradient(
        &mut self,
        base: &[f64],
        u: &[f64],
        f: f64,
        ev: &mut dyn Evaluator,
    ) -> Result<Vec<f64>, PlanError> {
        let probes: Vec<Vec<f64>> = (0..u.len())
            .map(|i| {
                let mut p = u.to_vec();
                p[i] += if p[i] + FD_STEP <= 1.0 {
                    FD_STEP
                } else {
                    -FD_STEP
                };
                p
            })
            .collect();
        let r = self.cost(base, &probes, ev)?;
        Ok((0..u.len())
            .map(|i| {
                let c = r[i].0.cost_s;
                if c.is_finite() {
                    (c - f) / (probes[i][i] - u[i])
                } else {
                    0.0
                }
            })
            .collect())
    }
}

/// Polishes `genes` (cost `best`) for at most `budget` evaluations; `on_step` sees the
/// best cost and the evaluations spent after every step, and stops the polish there with
/// `Break`. Never returns a worse candidate.
pub fn polish(
    enc: &Encoding,
    evaluator: &mut dyn Evaluator,
    genes: &[f64],
    best: Evaluation,
    budget: u64,
    on_step: &mut dyn FnMut(f64, u64) -> ControlFlow<()>,
) -> Result<Polished, PlanError> {
    let unit = enc.unit_box();
    let n = unit.len();
    let mut out = Polished {
        genes: genes.to_vec(),
        best,
        evaluations: 0,
        iterations: 0,
    };
    if n == 0 || !best.cost_s.is_finite() || budget < (2 * n + TRIALS) as u64 {
        return Ok(out);
    }
    let mut sp = Space {
        unit,
        enc,
        genes: Vec::new(),
        points: Vec::new(),
        evals: Vec::new(),
        used: 0,
    };
    let mut u = sp.to_u(genes);
    let mut f = best.cost_s;
    let mut g = sp.gradient(&out.genes, &u, f, evaluator)?;
    let mut mem: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
    // The largest move of one gene in a step, in units of its range.
    let mut step = 1e-2;
    while sp.used + (n + TRIALS) as u64 <= budget && step > 1e-12 {
        let mut d = direction(&g, &mem);
        if dot(&d, &g) >= 0.0 {
            mem.clear();
            d = g.iter().map(|v| -v).collect();
        }
        let dmax = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if dmax <= 0.0 {
            break;
        }
        let trials: Vec<Vec<f64>> = (0..TRIALS)
            .map(|j| {
                let a = step * 0.5f64.powi(j as i32) / dmax;
                u.iter()
                    .zip(&d)
                    .map(|(x, di)| (x + a * di).clamp(0.0, 1.0))
                    .collect()
            })
            .collect();
        let tried = sp.cost(&out.genes, &trials, evaluator)?;
        out.iterations += 1;
        let Some((j, (e, genes))) = tried
            .into_iter()
            .enumerate()
            .min_by(|a, b| a.1.0.cost_s.total_cmp(&b.1.0.cost_s))
        else {
            break;
        };
        if e.cost_s < f {
            let s: Vec<f64> = trials[j].iter().zip(&u).map(|(a, b)| a - b).collect();
            u = trials[j].clone();
            f = e.cost_s;
            out.best = e;
            out.genes = genes;
            // Grow the step again after a step that needed to shrink little.
            step = (step * 0.5f64.powi(j as i32) * 2.0).min(0.1);
            if sp.used + n as u64 > budget {
                let _ = on_step(f, sp.used);
                break;
            }
            let new_g = sp.gradient(&out.genes, &u, f, evaluator)?;
            let y: Vec<f64> = new_g.iter().zip(&g).map(|(a, b)| a - b).collect();
            if dot(&s, &y) > 1e-12 {
                mem.push((s, y));
                if mem.len() > MEMORY {
                    mem.remove(0);
                }
            }
            g = new_g;
        } else if !mem.is_empty() {
            // The quasi-Newton direction failed: try steepest descent from here.
            mem.clear();
        } else {
            step *= 0.5f64.powi(TRIALS as i32);
        }
        if on_step(f, sp.used).is_break() {
            break;
        }
    }
    out.evaluations = sp.used;
    Ok(out)
}

/// Polishes `genes` (cost `best`) with a local CMA-ES ([`super::cmaes`]) of `lambda`
/// samples a generation, starting at step `sigma` (units of each gene's range), for at most
/// `budget` evaluations, until its step falls below `1e-9` of the ranges. Where L-BFGS
/// stops on an obstacle's boundary, this slides along it. Never returns a worse candidate.
#[allow(clippy::too_many_arguments)]
pub fn polish_cmaes(
    enc: &Encoding,
    evaluator: &mut dyn Evaluator,
    genes: &[f64],
    best: Evaluation,
    budget: u64,
    sigma: f64,
    lambda: usize,
    seed: u64,
    on_step: &mut dyn FnMut(f64, u64) -> ControlFlow<()>,
) -> Result<Polished, PlanError> {
    let mut out = Polished {
        genes: genes.to_vec(),
        best,
        evaluations: 0,
        iterations: 0,
    };
    let n2 = enc.genes();
    if !best.cost_s.is_finite() || lambda < 2 || enc.unit_box().is_empty() {
        return Ok(out);
    }
    let rng = ChaCha8Rng::seed_from_u64(seed);
    let mut es = Cmaes::local(enc.clone(), lambda, genes, sigma, rng);
    let mut points = vec![0.0; lambda * n2];
    let mut evals = vec![Evaluation::UNEVALUATED; lambda];
    let mut costs = vec![0.0; lambda];
    while out.evaluations + lambda as u64 <= budget && es.spread() > 1e-9 {
        enc.to_points(es.genes(), &mut points);
        evaluator.evaluate(&points, &mut evals)?;
        out.evaluations += lambda as u64;
        out.iterations += 1;
        for (i, e) in evals.iter().enumerate() {
            costs[i] = e.cost_s;
            if e.cost_s < out.best.cost_s {
                out.best = *e;
                out.genes.copy_from_slice(&es.genes()[i * n2..(i + 1) * n2]);
            }
        }
        es.advance(&costs, out.iterations, 0);
        if on_step(out.best.cost_s, out.evaluations).is_break() {
            break;
        }
    }
    Ok(out)
}

/// The polish the search uses: L-BFGS ([`polish`]) with at most a quarter of `budget` (it
/// takes the smooth part of the way fast, and stops early where it cannot go on), then a
/// local CMA-ES ([`polish_cmaes`]) from where it stopped with the rest (it goes on along an
/// obstacle's boundary, where the best paths lie and L-BFGS stops). `seed` draws the
/// CMA-ES's samples.
pub fn refine(
    enc: &Encoding,
    evaluator: &mut dyn Evaluator,
    genes: &[f64],
    best: Evaluation,
    budget: u64,
    seed: u64,
    on_step: &mut dyn FnMut(f64, u64) -> ControlFlow<()>,
) -> Result<Polished, PlanError> {
    let mut stopped = false;
    let mut watched = |c: f64, used: u64| {
        let flow = on_step(c, used);
        stopped |= flow.is_break();
        flow
    };
    let first = polish(enc, evaluator, genes, best, budget / 4, &mut watched)?;
    if stopped {
        return Ok(first);
    }
    let done = first.evaluations;
    let free = enc.unit_box().len();
    let mut then = |c: f64, used: u64| on_step(c, done + used);
    let second = polish_cmaes(
        enc,
        evaluator,
        &first.genes,
        first.best,
        budget.saturating_sub(done),
        CMAES_SIGMA,
        cmaes_lambda(free),
        seed,
        &mut then,
    )?;
    Ok(Polished {
        genes: second.genes,
        best: second.best,
        evaluations: done + second.evaluations,
        iterations: first.iterations + second.iterations,
    })
}

/// The fewest evaluations worth one [`refine`] over `free` free genes: ten L-BFGS steps
/// (its quarter) and the CMA-ES's generations with the rest, forty at least. Given less,
/// the CMA-ES stops before its step has adapted (measured: GA-ASD on `paper-fixed` at
/// 20,000 evaluations, four candidates of ~1,000 each ended up to 0.27 % above two of
/// ~2,000; docs/PERFORMANCE.md).
pub fn refine_minimum(free: usize) -> u64 {
    let lbfgs = 10 * (free + TRIALS) as u64;
    (4 * lbfgs).max(lbfgs + 40 * cmaes_lambda(free) as u64)
}

/// The local CMA-ES's first step, in units of each gene's range: the candidates come from
/// a population that has mostly converged.
pub const CMAES_SIGMA: f64 = 0.02;

/// The local CMA-ES's samples a generation for `n` free genes: twice the tutorial's
/// default `4 + 3 ln n`.
pub fn cmaes_lambda(n: usize) -> usize {
    2 * (4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize)
}
