//! The host-side optimization loop (MODEL.md §7–10): GA or QPSO over an FS/CC/ASD gene
//! encoding, one batched [`Evaluator`] call per iteration.
//!
//! Solvers are small state machines in the argmin manner: they hold their population and
//! an RNG, and [`Solver::advance`] turns the costs of one generation into the genes of the
//! next. The driver ([`plan`]) owns everything around them: evaluation, the best-so-far,
//! history, the stopping rule and the observer. Because a solver never calls the evaluator
//! itself, K runs can later share one batched evaluation by stepping in lockstep.

pub mod cmaes;
pub mod ga;
pub mod polish;
pub mod qpso;
pub mod registry;
pub mod search;

use std::ops::ControlFlow;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::evaluation::{EvalError, Evaluation, Evaluator};
use crate::model::scenario::Scenario;
use crate::model::schemes::{Encoding, Scheme, SchemeError};
use crate::model::setting::{SettingError, require};

pub use cmaes::{Cmaes, CmaesParams};
pub use ga::{Ga, GaParams, Selection};
pub use qpso::{Qpso, QpsoParams};
pub use registry::{Algorithm, Custom, SolverFactory};
pub use search::{SearchSettings, SearchStats, search};

/// The stopping rule of Eq. 39 (MODEL.md §10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopRule {
    pub window: usize,
    pub tol: f64,
}

impl Default for StopRule {
    fn default() -> Self {
        StopRule {
            window: 5,
            tol: 1e-6,
        }
    }
}

impl StopRule {
    /// `E_t` after iteration `t = best.len() - 1`, where `best[t]` is `B_t`; `None` while
    /// `t <= w` or `B_{t-w}` is infinite.
    pub fn criterion(&self, best: &[f64]) -> Option<f64> {
        let w = self.window;
        let t = best.len().checked_sub(1)?;
        if t <= w || !best[t - w].is_finite() {
            return None;
        }
        let mut e = 0.0;
        let mut weight = 1.0;
        for i in 1..=w {
            let (newer, older) = (best[t - i + 1], best[t - i]);
            e += weight * (newer - older).abs() / newer;
            weight *= 0.5;
        }
        Some(e)
    }

    pub fn fires(&self, best: &[f64]) -> bool {
        self.criterion(best).is_some_and(|e| e < self.tol)
    }
}

/// Everything that defines a run; the paper's values are the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSettings {
    /// The optimizer and its parameters.
    pub algorithm: Algorithm,
    pub scheme: Scheme,
    /// `rho`.
    pub population: usize,
    /// `g`: iterations after the initial population.
    pub iterations: usize,
    pub seed: u64,
    /// Stop early by Eq. 39 (off: run all `g` iterations, but still record when it would
    /// have fired).
    pub stop: bool,
    pub stop_rule: StopRule,
}

/// The paper's population and iterations, `(rho, g)` (MODEL.md §10).
pub const PAPER_SIZE: (usize, usize) = (200, 100);

impl Default for PlanSettings {
    fn default() -> Self {
        PlanSettings {
            algorithm: Algorithm::Ga(GaParams::default()),
            scheme: Scheme::Asd { per_annulus: 1 },
            population: PAPER_SIZE.0,
            iterations: PAPER_SIZE.1,
            seed: 0,
            stop: false,
            stop_rule: StopRule::default(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error(transparent)]
    Scheme(#[from] SchemeError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Setting(#[from] SettingError),
    #[error(
        "the evaluator works on paths of {evaluator} control points, the scenario has {scenario}"
    )]
    Mismatch { evaluator: usize, scenario: usize },
}

impl PlanSettings {
    /// `GA-ASD` and the like, for tables and legends.
    pub fn label(&self) -> String {
        format!(
            "{}-{}",
            self.algorithm.name().to_uppercase(),
            self.scheme.name().to_uppercase()
        )
    }

    pub fn validate(&self) -> Result<(), PlanError> {
        require(self.population >= 2, "pop", "at least 2", self.population)?;
        let w = self.stop_rule.window;
        require(w >= 1, "window", "at least 1", w)?;
        let tol = self.stop_rule.tol;
        require(
            tol.is_finite() && tol >= 0.0,
            "tol",
            "a finite number >= 0",
            tol,
        )?;
        self.algorithm.validate()?;
        Ok(())
    }
}

/// A population-based solver stepped by the driver.
pub trait Solver {
    /// The genes of the current population, `rho x 2m`, individual after individual.
    fn genes(&self) -> &[f64];
    /// Takes the costs of the current population and builds the next one, iteration `t`
    /// of `g` (1-based).
    fn advance(&mut self, costs: &[f64], t: usize, g: usize);
    /// Replaces individual `index` of the current (not yet evaluated) population with
    /// `genes`, which lie within the encoding's bounds: how a first population is seeded
    /// (`--init baseline`), a restart keeps the best so far, and islands migrate.
    fn seed(&mut self, index: usize, genes: &[f64]);
}

/// One iteration's record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// 0 for the initial population.
    pub iteration: usize,
    /// `B_t`.
    pub best_cost_s: f64,
    /// Mean cost of this iteration's feasible individuals (`None` when none was feasible).
    pub mean_feasible_cost_s: Option<f64>,
    pub feasible: usize,
    /// Evaluations so far.
    pub evaluations: u64,
    /// Wall seconds since the run began.
    pub wall_s: f64,
}

/// Called after every iteration; `Break` stops the run there. The optimizers' own, one
/// record at a time; `planning::Observer` is what a whole plan has to say (stages,
/// progress, warnings), and `planning::plan` feeds it from this.
pub trait IterationObserver {
    fn on_iteration(&mut self, _record: &IterationRecord) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer that watches nothing.
pub struct NoObserver;
impl IterationObserver for NoObserver {}

impl<F: FnMut(&IterationRecord) -> ControlFlow<()>> IterationObserver for F {
    fn on_iteration(&mut self, record: &IterationRecord) -> ControlFlow<()> {
        self(record)
    }
}

/// What a run found.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub settings: PlanSettings,
    /// The best individual's genes and Cartesian control points (cells); when nothing
    /// feasible was found, the individual with the shortest travel time.
    pub best_genes: Vec<f64>,
    pub best_points: Vec<f64>,
    pub best: Evaluation,
    pub history: Vec<IterationRecord>,
    /// The iteration at which the stopping rule stopped (or would have stopped) the run;
    /// `g` when it never fired. For a budgeted search ([`search()`]), whose islands restart
    /// and whose polish improves after the last generation, the first record of `history`
    /// (generations, then the polish's steps) whose best is within the rule's tolerance of
    /// the final best: see [`settled`].
    pub convergence_generation: usize,
    /// Whether the run ended early (stopping rule or observer).
    pub stopped_early: bool,
    pub evaluations: u64,
    pub wall_s: f64,
    /// The compute time this run used: its own host work plus its share (by paths) of each
    /// batched evaluation. Equals `wall_s` for a run alone; in lockstep it is what the run
    /// would have cost by itself, where `wall_s` counts the whole shared batch.
    pub compute_s: f64,
    /// What the budgeted search did beyond one run (islands, restarts, polish); `None` for
    /// a run of [`plan`].
    pub search: Option<search::SearchStats>,
    /// The genes of the candidates the run ranked at its end, its best first: what
    /// `planning::plan` has the f64 CPU evaluator confirm the answer from.
    pub finalists: Vec<Vec<f64>>,
}

impl RunResult {
    /// `B_t` over the iterations run.
    pub fn best_curve(&self) -> Vec<f64> {
        self.history.iter().map(|r| r.best_cost_s).collect()
    }

    /// The record of the convergence generation (`history[t].iteration == t`); `None`
    /// when the run recorded none.
    pub fn convergence_record(&self) -> Option<&IterationRecord> {
        self.history.get(self.convergence_generation)
    }

    /// `B_t` against the run's progress in the unit its summary counts: iterations for a
    /// run of [`plan`] (the paper's generations), evaluations for a budgeted search, whose
    /// islands run side by side and whose polish steps cost a varying number each.
    pub fn progress_curve(&self) -> (Progress, Vec<[f64; 2]>) {
        let unit = if self.search.is_some() {
            Progress::Evaluations
        } else {
            Progress::Iterations
        };
        let points = (self.history.iter())
            .map(|r| [unit.of(r), r.best_cost_s])
            .collect();
        (unit, points)
    }
}

/// What a convergence curve's horizontal axis counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    Iterations,
    Evaluations,
}

impl Progress {
    /// Where `r` lies along this axis.
    pub fn of(self, r: &IterationRecord) -> f64 {
        match self {
            Progress::Iterations => r.iteration as f64,
            Progress::Evaluations => r.evaluations as f64,
        }
    }
}

/// The first record whose best cost is within `tol` (relative) of the last record's: when
/// the run had, to that tolerance, found what it ended with. `None` when the last best is
/// not finite or there is no record.
pub fn settled(history: &[IterationRecord], tol: f64) -> Option<&IterationRecord> {
    let last = history.last()?.best_cost_s;
    if !last.is_finite() {
        return None;
    }
    history
        .iter()
        .find(|r| r.best_cost_s <= last + tol * last.abs())
}

/// One planner run in progress: its solver and everything the driver records about it.
/// [`plan`] steps one of these; [`plan_lockstep`] steps several with one evaluation per
/// generation.
struct Run {
    settings: PlanSettings,
    enc: Encoding,
    /// `Send`, so that runs in lockstep build their next populations in parallel.
    solver: Box<dyn Solver + Send>,
    points: Vec<f64>,
    costs: Vec<f64>,
    best_genes: Vec<f64>,
    best: Evaluation,
    /// `B_t` as one slice for the stopping rule: the values of `history`'s `best_cost_s`,
    /// kept apart so the rule reads them without gathering them every iteration.
    best_curve: Vec<f64>,
    history: Vec<IterationRecord>,
    convergence: Option<usize>,
    stopped_early: bool,
    evaluations: u64,
    /// The iteration whose population `points` holds.
    t: usize,
    done: bool,
    started: Instant,
    wall_s: f64,
    compute_s: f64,
}

impl Run {
    fn new(scenario: &Scenario, settings: &PlanSettings) -> Result<Run, PlanError> {
        settings.validate()?;
        let enc = Encoding::new(scenario, settings.scheme)?;
        let rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let rho = settings.population;
        let solver = settings.algorithm.build(enc.clone(), rho, rng);
        let n = enc.genes();
        let mut run = Run {
            settings: settings.clone(),
            points: vec![0.0; rho * n],
            costs: vec![0.0; rho],
            best_genes: vec![0.0; n],
            best: Evaluation::UNEVALUATED,
            best_curve: Vec::with_capacity(settings.iterations + 1),
            history: Vec::with_capacity(settings.iterations + 1),
            convergence: None,
            stopped_early: false,
            evaluations: 0,
            t: 0,
            done: false,
            started: Instant::now(),
            wall_s: 0.0,
            compute_s: 0.0,
            enc,
            solver,
        };
        run.enc.to_points(run.solver.genes(), &mut run.points);
        Ok(run)
    }

    /// Records the evaluations of iteration `t`, then either finishes or leaves the run
    /// ready for [`Run::step`] to build the population of `t + 1`.
    fn absorb(&mut self, evals: &[Evaluation], observer: &mut dyn FnMut(&IterationRecord) -> bool) {
        let n = self.enc.genes();
        let g = self.settings.iterations;
        let genes = self.solver.genes();
        self.evaluations += evals.len() as u64;
        let (mut sum, mut feasible) = (0.0, 0usize);
        for (i, e) in evals.iter().enumerate() {
            self.costs[i] = e.cost_s;
            if e.feasible() {
                sum += e.cost_s;
                feasible += 1;
            }
            if better(e, &self.best) {
                self.best = *e;
                self.best_genes.copy_from_slice(&genes[i * n..(i + 1) * n]);
            }
        }
        self.best_curve.push(self.best.cost_s);
        let record = IterationRecord {
            iteration: self.t,
            best_cost_s: self.best.cost_s,
            mean_feasible_cost_s: (feasible > 0).then(|| sum / feasible as f64),
            feasible,
            evaluations: self.evaluations,
            wall_s: self.started.elapsed().as_secs_f64(),
        };
        self.history.push(record);
        let fired = self.convergence.is_none() && self.settings.stop_rule.fires(&self.best_curve);
        if fired {
            self.convergence = Some(self.t);
        }
        let observer_stop = !observer(&record);
        if self.t == g {
            self.finish();
        } else if (fired && self.settings.stop) || observer_stop {
            self.stopped_early = true;
            if self.convergence.is_none() {
                self.convergence = Some(self.t);
            }
            self.finish();
        }
    }

    /// Builds the population of the next iteration from the costs [`Run::absorb`] took;
    /// nothing once the run is done.
    fn step(&mut self) {
        if self.done {
            return;
        }
        self.t += 1;
        self.solver
            .advance(&self.costs, self.t, self.settings.iterations);
        self.enc.to_points(self.solver.genes(), &mut self.points);
    }

    fn finish(&mut self) {
        self.done = true;
        self.wall_s = self.started.elapsed().as_secs_f64();
    }

    fn result(self) -> RunResult {
        let mut best_points = vec![0.0; self.best_genes.len()];
        self.enc.to_points(&self.best_genes, &mut best_points);
        RunResult {
            convergence_generation: self.convergence.unwrap_or(self.settings.iterations),
            settings: self.settings,
            best_genes: self.best_genes.clone(),
            best_points,
            best: self.best,
            history: self.history,
            stopped_early: self.stopped_early,
            evaluations: self.evaluations,
            wall_s: self.wall_s,
            compute_s: self.compute_s,
            search: None,
            finalists: vec![self.best_genes.clone()],
        }
    }
}

fn check_evaluator(scenario: &Scenario, evaluator: &dyn Evaluator) -> Result<(), PlanError> {
    if evaluator.control_points() != scenario.path.control_points {
        return Err(PlanError::Mismatch {
            evaluator: evaluator.control_points(),
            scenario: scenario.path.control_points,
        });
    }
    Ok(())
}

/// Runs one planner on a scenario.
pub fn plan(
    scenario: &Scenario,
    settings: &PlanSettings,
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn IterationObserver,
) -> Result<RunResult, PlanError> {
    check_evaluator(scenario, evaluator)?;
    let mut run = Run::new(scenario, settings)?;
    let mut evals = vec![Evaluation::UNEVALUATED; settings.population];
    let mut watch = |r: &IterationRecord| observer.on_iteration(r).is_continue();
    while !run.done {
        evaluator.evaluate(&run.points, &mut evals)?;
        run.absorb(&evals, &mut watch);
        run.step();
    }
    run.compute_s = run.wall_s;
    Ok(run.result())
}

/// Runs several planners (typically one algorithm and scheme with different seeds) in
/// lockstep: every generation, the populations of all runs still going are evaluated in
/// **one** call, e.g. 100 runs x 200 paths as one 20,000-path GPU dispatch. Each run's
/// result is identical to running it alone with [`plan`] on the same backend; its
/// `wall_s` is the time until it finished, shared hardware included. The observer gets
/// the run's index with each record.
pub fn plan_lockstep(
    scenario: &Scenario,
    settings: &[PlanSettings],
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn FnMut(usize, &IterationRecord) -> ControlFlow<()>,
) -> Result<Vec<RunResult>, PlanError> {
    let mut results: Vec<Option<RunResult>> = vec![None; settings.len()];
    plan_lockstep_with(scenario, settings, evaluator, observer, &mut |i, r| {
        results[i] = Some(r)
    })?;
    Ok(results
        .into_iter()
        // `plan_lockstep_with` returns Ok only once every run is taken out as done and
        // handed to `on_done`, so every slot is filled.
        .map(|r| r.expect("every run finishes"))
        .collect())
}

/// [`plan_lockstep`] handing each result to `on_done` the moment its run finishes, so a
/// long study can save it before the others are through.
pub fn plan_lockstep_with(
    scenario: &Scenario,
    settings: &[PlanSettings],
    evaluator: &mut dyn Evaluator,
    observer: &mut dyn FnMut(usize, &IterationRecord) -> ControlFlow<()>,
    on_done: &mut dyn FnMut(usize, RunResult),
) -> Result<(), PlanError> {
    check_evaluator(scenario, evaluator)?;
    let mut runs = settings
        .iter()
        .map(|s| Run::new(scenario, s).map(Some))
        .collect::<Result<Vec<_>, _>>()?;
    let mut points = Vec::new();
    let mut evals = Vec::new();
    loop {
        // `active` holds exactly the indices whose run is Some; runs are taken out only
        // after the loops below, so each `expect("active")` holds.
        let active: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].is_some()).collect();
        if active.is_empty() {
            return Ok(());
        }
        points.clear();
        let mut total = 0;
        for &i in &active {
            let run = runs[i].as_ref().expect("active");
            points.extend_from_slice(&run.points);
            total += run.settings.population;
        }
        evals.clear();
        evals.resize(total, Evaluation::UNEVALUATED);
        let t0 = Instant::now();
        evaluator.evaluate(&points, &mut evals)?;
        let per_path = t0.elapsed().as_secs_f64() / total as f64;
        // Records and the observer run by run, in order; then every run builds its next
        // population in parallel (each has its own random stream, so nothing changes but
        // the time); then the finished runs are handed over, in order.
        let mut offset = 0;
        for &i in &active {
            let run = runs[i].as_mut().expect("active");
            let rho = run.settings.population;
            let t1 = Instant::now();
            let mut watch = |r: &IterationRecord| observer(i, r).is_continue();
            run.absorb(&evals[offset..offset + rho], &mut watch);
            run.compute_s += per_path * rho as f64 + t1.elapsed().as_secs_f64();
            offset += rho;
        }
        runs.par_iter_mut().flatten().for_each(|run| {
            let t2 = Instant::now();
            run.step();
            run.compute_s += t2.elapsed().as_secs_f64();
        });
        for &i in &active {
            if runs[i].as_ref().is_some_and(|r| r.done) {
                let done = runs[i].take().expect("active");
                on_done(i, done.result());
            }
        }
    }
}

/// Lower cost wins; among infeasible paths, a defined shorter travel time wins, so that a
/// run with no feasible path still reports its most promising one.
fn better(e: &Evaluation, best: &Evaluation) -> bool {
    if e.cost_s != best.cost_s {
        return e.cost_s < best.cost_s;
    }
    if e.cost_s.is_finite() {
        return false;
    }
    match (e.travel_time_s, best.travel_time_s) {
        (Some(a), Some(b)) => a < b,
        (Some(_), None) => true,
        _ => best.failure.is_none() && e.failure.is_some(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stopping_criterion_against_hand_computation() {
        // B = 10, 9, 8, 8, 8, 8, 8 (w = 5): at t = 5, B_0 is finite but t <= w.
        let rule = StopRule {
            window: 5,
            tol: 1e-6,
        };
        let b = [10.0, 9.0, 8.0, 8.0, 8.0, 8.0];
        assert_eq!(rule.criterion(&b), None);
        // t = 6: terms i = 1..5 compare (B6,B5), (B5,B4), (B4,B3), (B3,B2), (B2,B1):
        // 0 + 0 + 0 + 0 + 0.5^4 * |8 - 9| / 8 = 0.0625 / 8 = 0.0078125.
        let b = [10.0, 9.0, 8.0, 8.0, 8.0, 8.0, 8.0];
        assert_eq!(rule.criterion(&b), Some(0.0078125));
        assert!(!rule.fires(&b));
        // t = 7: every term 0 -> fires.
        let b = [10.0, 9.0, 8.0, 8.0, 8.0, 8.0, 8.0, 8.0];
        assert_eq!(rule.criterion(&b), Some(0.0));
        assert!(rule.fires(&b));
        // Mixed: B = 20, 16, 12, 10, 10, 9 with w = 2 at t = 5:
        // |9 - 10| / 9 + 0.5 |10 - 10| / 10 = 1/9.
        let r2 = StopRule {
            window: 2,
            tol: 0.2,
        };
        let b = [20.0, 16.0, 12.0, 10.0, 10.0, 9.0];
        assert!((r2.criterion(&b).unwrap() - 1.0 / 9.0).abs() < 1e-15);
        assert!(r2.fires(&b));
        // An infinite B_{t-w} defers the rule.
        let inf = f64::INFINITY;
        let b = [inf, inf, inf, inf, 5.0, 5.0];
        assert_eq!(r2.criterion(&b), None);
    }

    fn record(iteration: usize, best_cost_s: f64) -> IterationRecord {
        IterationRecord {
            iteration,
            best_cost_s,
            mean_feasible_cost_s: None,
            feasible: 1,
            evaluations: 10 * (iteration as u64 + 1),
            wall_s: 0.0,
        }
    }

    #[test]
    fn a_run_settles_at_the_first_record_within_the_tolerance_of_its_last() {
        let h: Vec<IterationRecord> = [f64::INFINITY, 120.0, 100.00005, 100.00001, 100.0]
            .iter()
            .enumerate()
            .map(|(i, &b)| record(i, b))
            .collect();
        // 1e-6 of 100 is 1e-4: 100.00005 is within it, 120 is not.
        assert_eq!(settled(&h, 1e-6).map(|r| r.iteration), Some(2));
        assert_eq!(settled(&h, 0.0).map(|r| r.iteration), Some(4));
        assert_eq!(settled(&h[..1], 1e-6).map(|r| r.iteration), None);
        assert!(settled(&[], 1e-6).is_none());
    }
}
