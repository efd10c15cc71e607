//! Search that gets better with the budget (beyond MODEL.md; `--preset paper` does none of
//! it). The paper's GA and QPSO, run once, stall far from the optimum however large the
//! population, as the EC literature and the GPU EC libraries (EvoX, evosax) know; so:
//!
//! - **islands**: several independent populations, each its own `Run` with its own random
//!   stream, evaluated together in one batched call per generation (a GPU sees all of
//!   them at once);
//! - **migration**: every few generations each island's best replaces an individual of the
//!   next island (a ring), so a good basin found by one spreads;
//! - **restarts**: an island whose schedule ran out (its `g` iterations, or earlier when
//!   `--stop` lets the rule of Eq. 39 end it) starts again: on its odd epochs from its own
//!   best so far (refining its basin), on its even ones from a fresh random population
//!   (exploring), so the number of basins sampled grows with the budget. (Stopping at the
//!   rule's first firing throws away QPSO's late, exploiting phase, where most of its gains
//!   are; measured.)
//! - **seeds**: given paths (`--init baseline`: the graph baseline's spline-family fit) go
//!   into the first population of every island;
//! - **polish**: L-BFGS over the genes, then a local CMA-ES from where it stopped
//!   ([`super::polish::refine`]): of each epoch's best when the
//!   epoch ends (so candidates are ranked by the floor of their basin, not by how far down
//!   a random population got), and at the end of the few best distinct candidates.
//!
//! Every evaluation counts against the budget: no new generation starts once the budget
//! less the polish's share is spent, so the total exceeds it by at most one generation.

use std::ops::ControlFlow;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::polish::{refine, refine_minimum};
use super::{
    IterationObserver, IterationRecord, PlanError, PlanSettings, Run, RunResult, better,
    check_evaluator,
};
use crate::evaluation::{Evaluation, Evaluator};
use crate::model::scenario::Scenario;
use crate::model::schemes::Encoding;
use crate::model::setting::require;

/// A budgeted search: `base` is each island's run (its population, its iterations per
/// epoch, its stopping rule), the rest how the islands work together.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchSettings {
    pub base: PlanSettings,
    /// Evaluations in all: islands, restarts and polish.
    pub budget: u64,
    pub islands: usize,
    /// Generations between migrations; 0 for none.
    pub migrate_every: usize,
    /// Restart an island when it stalls or its schedule ends (else it stops).
    pub restarts: bool,
    /// Polish (L-BFGS, then CMA-ES): each epoch's best (`epoch_polish`) and, at the end, the best
    /// candidates (`polish_candidates`).
    pub polish: bool,
    /// The share of the budget kept for the polish at the end.
    pub polish_share: f64,
    /// Distinct candidates (the best of each island's epochs) polished at the end, best
    /// first; 1 polishes the overall best only.
    pub polish_candidates: usize,
    /// Evaluations the polish of each finished epoch's best may spend, out of the islands'
    /// share (0: none); only with `polish`.
    pub epoch_polish: u64,
    /// Paths (the `m` control points, cells) put into every island's first population.
    pub seeds: Vec<Vec<f64>>,
}

/// What a search did, for `result.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchStats {
    pub budget: u64,
    pub islands: usize,
    pub migrate_every: usize,
    pub restarts: usize,
    pub migrations: usize,
    pub seeds: usize,
    pub generations: usize,
    /// The best cost before the end polish (after the epochs' polishes), s; `None` when
    /// it was infinite.
    pub before_polish_s: Option<f64>,
    /// Spent polishing each epoch's best (counted in the islands' share).
    pub epoch_polish_evaluations: u64,
    /// Candidates polished at the end.
    pub polished_candidates: usize,
    /// Spent by the polish at the end.
    pub polish_evaluations: u64,
    pub polish_iterations: usize,
}

impl SearchSettings {
    pub fn validate(&self) -> Result<(), PlanError> {
        self.base.validate()?;
        require(self.islands >= 1, "islands", "at least 1", self.islands)?;
        require(
            self.polish_candidates >= 1,
            "polish-candidates",
            "at least 1",
            self.polish_candidates,
        )?;
        let generation = (self.islands * self.base.population) as u64;
        require(
            self.budget >= generation,
            "budget",
            "at least one generation of every island (islands x pop evaluations)",
            self.budget,
        )?;
        let p = self.polish_share;
        require(
            p.is_finite() && (0.0..1.0).contains(&p),
            "polish-share",
            "a number in [0, 1)",
            p,
        )?;
        Ok(())
    }
}

/// The seed of island `k`'s `epoch`-th run: the run's own seed for the first island's first
/// run (so one island without restarts is [`super::plan`]'s run), distinct streams else.
fn island_seed(seed: u64, k: usize, epoch: usize) -> u64 {
    if k == 0 && epoch == 0 {
        return seed;
    }
    let mut z = seed
        ^ (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (epoch as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03);
    // splitmix64's finaliser.
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A run of island `k`, `epoch`, with `seeds` (genes) in its first individuals.
fn island(
    scenario: &Scenario,
    s: &SearchSettings,
    k: usize,
    epoch: usize,
    seeds: &[Vec<f64>],
) -> Result<Run, PlanError> {
    let settings = PlanSettings {
        seed: island_seed(s.base.seed, k, epoch),
        ..s.base.clone()
    };
    let mut run = Run::new(scenario, &settings)?;
    for (i, g) in seeds.iter().take(settings.population).enumerate() {
        run.solver.seed(i, g);
    }
    if !seeds.is_empty() {
        run.enc.to_points(run.solver.genes(), &mut run.points);
    }
    Ok(run)
}

/// A candidate the polish may take: a cost and its genes.
type Candidate = (Evaluation, Vec<f64>);

/// The genes an island's next epoch starts from: its best so far on odd epochs (it refines
/// its own basin, so its first epoch gets a second schedule), none on even ones (it
/// explores afresh; epoch 0 is random or seeded).
/// Seeding every restart with the overall best, as this search first did, pulled every
/// island into one basin; seeding each with its own kept one basin per island for good
/// (docs/PERFORMANCE.md).
fn restart_seed(epoch: usize, island_best: &Candidate) -> Option<Vec<f64>> {
    (!epoch.is_multiple_of(2) && island_best.0.cost_s.is_finite()).then(|| island_best.1.clone())
}

/// Up to `k` of `pool`, best first, each at least 1 % of the genes' ranges (RMS) from those
/// taken before it: one per basin, not eight copies of the best.
fn distinct_best(enc: &Encoding, mut pool: Vec<Candidate>, k: usize) -> Vec<Candidate> {
    pool.sort_by(|a, b| a.0.cost_s.total_cmp(&b.0.cost_s));
    let n = enc.genes();
    let mut chosen: Vec<Candidate> = Vec::new();
    for (e, g) in pool {
        if chosen.len() == k {
            break;
        }
        let far = |c: &Candidate| {
            let d2: f64 = (0..n)
                .map(|d| ((g[d] - c.1[d]) / (enc.hi[d] - enc.lo[d]).max(1e-12)).powi(2))
                .sum();
            (d2 / n as f64).sqrt() > 0.01
        };
        if chosen.iter().all(far) {
            chosen.push((e, g));
        }
    }
    chosen
}

/// Runs the budgeted search; the observer sees one record per generation of all islands
/// (and one per polish step), with the best over all of them.
pub fn search(
    scenario: &Scenario,
    s: &SearchSettings,
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn IterationObserver,
) -> Result<RunResult, PlanError> {
    check_evaluator(scenario, evaluator)?;
    s.validate()?;
    let mut state = Search::new(scenario, s)?;
    while state.generation(evaluator, observer)? {
        state.end_epochs(evaluator)?;
        state.migrate();
    }
    state.stats.before_polish_s = state.best.cost_s.is_finite().then_some(state.best.cost_s);
    let ranked = if s.polish && !state.stopped {
        state.end_polish(evaluator, observer)?
    } else {
        Vec::new()
    };
    Ok(state.finish(ranked))
}

/// What the search carries from one generation to the next.
struct Search<'a> {
    scenario: &'a Scenario,
    s: &'a SearchSettings,
    enc: Encoding,
    started: Instant,
    islands: Vec<Option<Run>>,
    epochs: Vec<usize>,
    /// The evaluations the islands may spend; the polish has the rest.
    island_budget: u64,
    best: Evaluation,
    best_genes: Vec<f64>,
    history: Vec<IterationRecord>,
    stats: SearchStats,
    evaluations: u64,
    points: Vec<f64>,
    evals: Vec<Evaluation>,
    stopped: bool,
    /// The best of every island's every epoch (the end polish chooses among them), and of
    /// each island over its epochs (where its refining epochs start).
    pool: Vec<Candidate>,
    island_best: Vec<Candidate>,
}

impl<'a> Search<'a> {
    fn new(scenario: &'a Scenario, s: &'a SearchSettings) -> Result<Search<'a>, PlanError> {
        let started = Instant::now();
        let enc = Encoding::new(scenario, s.base.scheme)?;
        let n = enc.genes();
        let seeds: Vec<Vec<f64>> = s.seeds.iter().map(|p| enc.to_genes(p)).collect();
        let islands = (0..s.islands)
            .map(|k| island(scenario, s, k, 0, &seeds).map(Some))
            .collect::<Result<Vec<_>, _>>()?;
        let polish_reserve = if s.polish {
            (s.budget as f64 * s.polish_share) as u64
        } else {
            0
        };
        Ok(Search {
            scenario,
            s,
            enc,
            started,
            islands,
            epochs: vec![0usize; s.islands],
            island_budget: s.budget - polish_reserve,
            best: Evaluation::UNEVALUATED,
            best_genes: vec![0.0; n],
            history: Vec::new(),
            stats: SearchStats {
                budget: s.budget,
                islands: s.islands,
                migrate_every: s.migrate_every,
                restarts: 0,
                migrations: 0,
                seeds: seeds.len(),
                generations: 0,
                before_polish_s: None,
                epoch_polish_evaluations: 0,
                polished_candidates: 0,
                polish_evaluations: 0,
                polish_iterations: 0,
            },
            evaluations: 0,
            points: Vec::new(),
            evals: Vec::new(),
            stopped: false,
            pool: Vec::new(),
            island_best: vec![(Evaluation::UNEVALUATED, Vec::new()); s.islands],
        })
    }

    /// One generation of every active island, evaluated together, recorded and stepped;
    /// false (nothing run) once the islands are done or their budget would be passed, or
    /// after the observer said stop.
    fn generation(
        &mut self,
        evaluator: &mut dyn Evaluator,
        observer: &mut dyn IterationObserver,
    ) -> Result<bool, PlanError> {
        let islands = &mut self.islands;
        let active: Vec<usize> = (0..islands.len())
            .filter(|&k| islands[k].is_some())
            .collect();
        let size: u64 = active
            .iter()
            .map(|&k| {
                islands[k]
                    .as_ref()
                    .map_or(0, |r| r.settings.population as u64)
            })
            .sum();
        if active.is_empty()
            || (self.evaluations > 0 && self.evaluations + size > self.island_budget)
        {
            return Ok(false);
        }
        self.points.clear();
        for &k in &active {
            if let Some(run) = &islands[k] {
                self.points.extend_from_slice(&run.points);
            }
        }
        self.evals.clear();
        self.evals.resize(size as usize, Evaluation::UNEVALUATED);
        evaluator.evaluate(&self.points, &mut self.evals)?;
        self.evaluations += size;
        let (mut sum, mut feasible) = (0.0, 0usize);
        let mut offset = 0;
        for &k in &active {
            let Some(run) = islands[k].as_mut() else {
                continue;
            };
            let rho = run.settings.population;
            let part = &self.evals[offset..offset + rho];
            for e in part.iter().filter(|e| e.feasible()) {
                sum += e.cost_s;
                feasible += 1;
            }
            run.absorb(part, &mut |_| true);
            if better(&run.best, &self.best) {
                self.best = run.best;
                self.best_genes.copy_from_slice(&run.best_genes);
            }
            offset += rho;
        }
        let record = IterationRecord {
            iteration: self.stats.generations,
            best_cost_s: self.best.cost_s,
            mean_feasible_cost_s: (feasible > 0).then(|| sum / feasible as f64),
            feasible,
            evaluations: self.evaluations,
            wall_s: self.started.elapsed().as_secs_f64(),
        };
        self.history.push(record);
        self.stats.generations += 1;
        if observer.on_iteration(&record) == ControlFlow::Break(()) {
            self.stopped = true;
            return Ok(false);
        }
        islands.par_iter_mut().flatten().for_each(|run| run.step());
        Ok(true)
    }

    /// Every island whose epoch ended: its best polished (within what the islands have
    /// left) into the pool, so that the pool ranks basins by their floors, not by how far
    /// down an epoch got; then restarted, or retired without restarts.
    fn end_epochs(&mut self, evaluator: &mut dyn Evaluator) -> Result<(), PlanError> {
        let s = self.s;
        for k in 0..self.islands.len() {
            let Some(run) = self.islands[k].as_ref().filter(|r| r.done) else {
                continue;
            };
            let mut found: Candidate = (run.best, run.best_genes.clone());
            let cap = s
                .epoch_polish
                .min(self.island_budget.saturating_sub(self.evaluations));
            if s.polish && cap > 0 && found.0.cost_s.is_finite() {
                let seed = island_seed(s.base.seed, k, self.epochs[k]) ^ 0x5EED;
                let p = refine(
                    &self.enc,
                    evaluator,
                    &found.1,
                    found.0,
                    cap,
                    seed,
                    &mut |_, _| ControlFlow::Continue(()),
                )?;
                self.evaluations += p.evaluations;
                self.stats.epoch_polish_evaluations += p.evaluations;
                if better(&p.best, &found.0) {
                    found = (p.best, p.genes);
                }
                if better(&found.0, &self.best) {
                    self.best = found.0;
                    self.best_genes.copy_from_slice(&found.1);
                }
            }
            if found.0.cost_s.is_finite() {
                if better(&found.0, &self.island_best[k].0) {
                    self.island_best[k] = found.clone();
                }
                self.pool.push(found);
            }
            self.islands[k] = if s.restarts {
                self.epochs[k] += 1;
                self.stats.restarts += 1;
                let from: Vec<Vec<f64>> = restart_seed(self.epochs[k], &self.island_best[k])
                    .into_iter()
                    .collect();
                Some(island(self.scenario, s, k, self.epochs[k], &from)?)
            } else {
                None
            };
        }
        Ok(())
    }

    /// Ring migration every `migrate_every` generations: each island's best into the next.
    fn migrate(&mut self) {
        let s = self.s;
        if !(s.migrate_every > 0
            && s.islands > 1
            && self.stats.generations.is_multiple_of(s.migrate_every))
        {
            return;
        }
        let islands = &mut self.islands;
        let migrants: Vec<Option<Vec<f64>>> = islands
            .iter()
            .map(|r| r.as_ref().map(|r| r.best_genes.clone()))
            .collect();
        for k in 0..islands.len() {
            let from = (k + islands.len() - 1) % islands.len();
            if let (Some(run), Some(g)) = (islands[k].as_mut(), &migrants[from]) {
                // Into the last individual: GA keeps its elites first, and a QPSO
                // particle's position only moves it to somewhere it may find better.
                let last = run.settings.population - 1;
                run.solver.seed(last, g);
                run.enc.to_points(run.solver.genes(), &mut run.points);
                self.stats.migrations += 1;
            }
        }
    }

    /// The end polish: the pool's distinct best (the islands still running end their
    /// epochs here; the overall best is always a candidate, it may be a seed's), each given
    /// an equal share of what is left; the polished candidates, for the CPU to confirm the
    /// answer from (`planning::plan`).
    fn end_polish(
        &mut self,
        evaluator: &mut dyn Evaluator,
        observer: &mut dyn IterationObserver,
    ) -> Result<Vec<Candidate>, PlanError> {
        let s = self.s;
        for run in self.islands.iter().flatten() {
            if run.best.cost_s.is_finite() {
                self.pool.push((run.best, run.best_genes.clone()));
            }
        }
        if self.best.cost_s.is_finite() {
            self.pool.push((self.best, self.best_genes.clone()));
        }
        // Each candidate gets what one refine is worth at least: a small budget is better
        // spent on the best few than spread thin.
        let left = s.budget.saturating_sub(self.evaluations);
        let affordable = (left / refine_minimum(self.enc.unit_box().len())).max(1) as usize;
        let chosen = distinct_best(
            &self.enc,
            std::mem::take(&mut self.pool),
            s.polish_candidates.clamp(1, affordable),
        );
        self.stats.polished_candidates = chosen.len();
        let mut ranked = Vec::new();
        for (i, (e, g)) in chosen.iter().enumerate() {
            // An equal share of what is left each; a polish that converges early leaves the
            // rest of its share to the next.
            let left = s.budget.saturating_sub(self.evaluations);
            let share = left / (chosen.len() - i) as u64;
            let (evaluations, best_cost, started) =
                (self.evaluations, self.best.cost_s, self.started);
            let (history, stopped) = (&mut self.history, &mut self.stopped);
            let mut on_step = |cost: f64, used: u64| {
                let record = IterationRecord {
                    iteration: history.len(),
                    best_cost_s: cost.min(best_cost),
                    mean_feasible_cost_s: None,
                    feasible: 1,
                    evaluations: evaluations + used,
                    wall_s: started.elapsed().as_secs_f64(),
                };
                history.push(record);
                let flow = observer.on_iteration(&record);
                *stopped |= flow.is_break();
                flow
            };
            let seed = island_seed(s.base.seed, usize::MAX - i, 0);
            let p = refine(&self.enc, evaluator, g, *e, share, seed, &mut on_step)?;
            ranked.push((p.best, p.genes.clone()));
            self.evaluations += p.evaluations;
            self.stats.polish_evaluations += p.evaluations;
            self.stats.polish_iterations += p.iterations;
            if better(&p.best, &self.best) {
                self.best = p.best;
                self.best_genes = p.genes;
            }
            // The observer said stop: no further candidate is polished.
            if self.stopped {
                break;
            }
        }
        Ok(ranked)
    }

    /// The result: the best, and the finalists in rank order (the polished candidates, or
    /// the pool's distinct best without a polish) after it.
    fn finish(self, mut ranked: Vec<Candidate>) -> RunResult {
        let s = self.s;
        if ranked.is_empty() {
            ranked = distinct_best(&self.enc, self.pool, s.polish_candidates.max(1));
        }
        ranked.sort_by(|a, b| {
            if better(&a.0, &b.0) {
                std::cmp::Ordering::Less
            } else if better(&b.0, &a.0) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        });
        let finalists = std::iter::once(self.best_genes.clone())
            .chain(ranked.into_iter().map(|(_, g)| g))
            .collect();
        let mut best_points = vec![0.0; self.enc.genes()];
        self.enc.to_points(&self.best_genes, &mut best_points);
        // The last generation is no convergence: the polish after it improves the best.
        let convergence_generation = super::settled(&self.history, s.base.stop_rule.tol)
            .map_or(self.history.len().saturating_sub(1), |r| r.iteration);
        let wall_s = self.started.elapsed().as_secs_f64();
        RunResult {
            settings: s.base.clone(),
            best_genes: self.best_genes,
            best_points,
            best: self.best,
            history: self.history,
            convergence_generation,
            stopped_early: self.stopped,
            evaluations: self.evaluations,
            wall_s,
            compute_s: wall_s,
            search: Some(self.stats),
            finalists,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(cost: f64, genes: &[f64]) -> Candidate {
        let e = Evaluation {
            cost_s: cost,
            travel_time_s: Some(cost),
            ..Evaluation::UNEVALUATED
        };
        (e, genes.to_vec())
    }

    #[test]
    fn restarts_alternate_between_exploring_and_refining() {
        let own = cand(10.0, &[1.0, 2.0]);
        assert_eq!(
            restart_seed(1, &own),
            Some(vec![1.0, 2.0]),
            "odd epochs refine"
        );
        assert_eq!(restart_seed(2, &own), None, "even epochs start afresh");
        assert_eq!(restart_seed(3, &own), Some(vec![1.0, 2.0]));
        assert_eq!(restart_seed(4, &own), None);
        // An island that found nothing feasible has nothing to refine.
        let none = (Evaluation::UNEVALUATED, vec![1.0, 2.0]);
        assert_eq!(restart_seed(1, &none), None);
    }

    #[test]
    fn the_end_polish_takes_one_candidate_per_basin_best_first() {
        let s = crate::testkit::open_scenario(2);
        let enc = Encoding::new(&s, crate::model::schemes::Scheme::Fs).unwrap();
        let (lo, hi) = (enc.lo.clone(), enc.hi.clone());
        let at =
            |f: f64| -> Vec<f64> { lo.iter().zip(&hi).map(|(l, h)| l + f * (h - l)).collect() };
        let pool = vec![
            cand(12.0, &at(0.5)),
            cand(10.0, &at(0.2)),
            // 0.1 % of the ranges from the best: the same basin, left out.
            cand(10.5, &at(0.201)),
            cand(11.0, &at(0.8)),
        ];
        let chosen = distinct_best(&enc, pool.clone(), 8);
        let costs: Vec<f64> = chosen.iter().map(|c| c.0.cost_s).collect();
        assert_eq!(costs, [10.0, 11.0, 12.0]);
        let two = distinct_best(&enc, pool, 2);
        assert_eq!(two.len(), 2);
        assert_eq!(two[1].0.cost_s, 11.0);
    }
}
