//! [`plan`]: what `asdplan plan` runs, as one library call. The preset chooses the
//! optimizer, scheme and budget; the reference (the graph baseline, or on a time-varying
//! scenario the level set, [`ReferenceKind`]) gives the search its seeds and the result its
//! gap; the answer is [`PlanResult`], which is `result.json`.
//!
//! Everything a run has to say while it works (progress, warnings) goes to an [`Observer`]:
//! the library prints nothing.

pub mod front;
pub mod graph;
pub mod lbfgs;
pub mod levelset;
pub mod mission;
pub mod objective;
pub mod opt;
pub mod preset;
pub mod result;

use objective::{Costed, Objective};
use std::ops::ControlFlow;

use crate::evaluation::backend::{Backend, make_evaluator};
use crate::evaluation::cpu::{CpuEvaluator, PathTrace};
use crate::evaluation::ensemble::{
    EnsembleObjective, EnsembleRecord, ensemble_evaluator, mean_scenario, trace_members,
};
use crate::evaluation::gpu::GpuError;
use crate::evaluation::{Evaluation, Evaluator};
use crate::model::scenario::{Scenario, ScenarioId};
use crate::model::schemes::{Encoding, Scheme, SchemeError};
use crate::planning::graph::{Baseline, GraphError, GraphSettings, Reference, TimedPath};
use crate::planning::levelset::{Exact, LevelSetError, LevelSetSettings};
use crate::planning::opt::{
    Algorithm, GaParams, IterationRecord, PlanError, PlanSettings, QpsoParams, RunResult,
    SearchSettings, StopRule,
};
use opt::PAPER_SIZE;
use preset::AUTO_SIZE;
pub use result::{
    Confirmation, GapRecord, HistoryRecord, PathPointRecord, PlanResult, SettingsRecord,
};

/// What a planner run has to say while it works; every method does nothing by default.
pub trait Observer {
    /// A stage of unknown length begins (`"graph baseline"`).
    fn stage(&mut self, _what: &str) {}
    /// The search begins: `steps` steps of `unit` (`"evaluations"`, `"iterations"`).
    fn start(&mut self, _steps: u64, _unit: &str) {}
    /// The search is at step `position`, its best cost so far `best_cost_s` (may be
    /// infinite); `Break` stops it there.
    fn progress(&mut self, _position: u64, _best_cost_s: f64) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    /// The search ended.
    fn finish(&mut self) {}
    /// Something the caller should hear about that does not stop the run.
    fn warning(&mut self, _message: &str) {}
    /// The preset has chosen what to run, before it runs (a search may take minutes).
    fn chose(&mut self, _choice: &Choice) {}
    /// A step of a longer job begins: a mission's re-plan at an epoch.
    fn note(&mut self, _line: &str) {}
}

/// An observer that hears nothing.
pub struct Silent;
impl Observer for Silent {}

/// Which settings the options leave out take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// A good path in a few seconds: QPSO over the open scheme with the baseline's bearings,
    /// islands seeded with the baseline's path, restarts and a polish, on a budget sized by
    /// [`preset::auto_budget`].
    #[default]
    Auto,
    /// The paper's settings exactly: GA over ASD, 200 x 100, random first population, one run.
    Paper,
}

impl Preset {
    /// The optimizer it runs when none is named.
    pub fn algorithm_name(self) -> &'static str {
        match self {
            Preset::Auto => "qpso",
            Preset::Paper => "ga",
        }
    }
}

/// The first population.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Init {
    /// Uniform within the scheme's bounds (MODEL.md §7).
    Random,
    /// With the reference's spline-family fits among it: the graph baseline's, and the
    /// level set's confirmed path's where it was solved.
    Baseline,
}

/// What a plan's gap is measured against, and what its search starts from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReferenceKind {
    /// The graph baseline's refined path; its spline fit seeds the search.
    Graph,
    /// The level set's least time `T*` with its error estimate (MODEL.md §18); the graph
    /// baseline's fit and the level set's confirmed path's both seed the search.
    LevelSet,
    /// The level set where the scenario is time-varying and 2-D, in place of the graph
    /// baseline (there the lattice's time-dependent edges make the baseline the weaker
    /// reference and the slower one); the graph baseline elsewhere, and wherever the level
    /// set has no confirmed path.
    #[default]
    Auto,
    /// No gap; the graph baseline still seeds the search.
    None,
}

/// The budgeted search's settings a caller may fix; each one left `None` takes the preset's.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchOptions {
    pub budget: Option<u64>,
    pub islands: Option<usize>,
    pub migrate_every: Option<usize>,
    pub restarts: Option<bool>,
    pub polish: Option<bool>,
    pub init: Option<Init>,
}

impl SearchOptions {
    fn any(&self) -> bool {
        self.budget.is_some()
            || self.islands.is_some()
            || self.migrate_every.is_some()
            || self.restarts.is_some()
            || self.polish.is_some()
            || self.init.is_some()
    }
}

/// Everything [`plan`] needs besides the scenario. `Default` is `asdplan plan`'s default.
#[derive(Debug, Clone)]
pub struct PlanOptions {
    pub preset: Preset,
    /// The optimizer with its parameters; `None`: the preset's, with default parameters.
    pub algorithm: Option<Algorithm>,
    /// The control-point scheme; `None`: the preset's (`auto`: the open scheme with the
    /// baseline's bearings when there is a baseline, else ASD; `paper`: ASD).
    pub scheme: Option<Scheme>,
    /// ASD's control points per annulus `q`, when the preset chooses ASD.
    pub per_annulus: usize,
    /// Population and iterations (per epoch of an island); `None`: the preset's.
    pub population: Option<usize>,
    pub iterations: Option<usize>,
    pub seed: u64,
    /// Whether the stopping rule of Eq. 39 ends a run early.
    pub stop: bool,
    pub stop_rule: StopRule,
    pub search: SearchOptions,
    /// The graph baseline's settings; `None` skips every reference (no gap, no seeds: the
    /// level set's confirmed path is refined by the baseline's steps).
    pub baseline: Option<GraphSettings>,
    /// What the gap is measured against and the search seeded from.
    pub reference: ReferenceKind,
    /// The level set's settings, where [`PlanOptions::reference`] solves it.
    pub levelset: LevelSetSettings,
    /// The evaluator [`plan`] makes (not [`plan_with`], which is given one).
    pub backend: Backend,
    /// Paths (the `m` control points, cells) among the search's first guesses: a mission's
    /// re-plan starts from the rest of its previous plan.
    pub warm_starts: Vec<Vec<f64>>,
    /// Room (metres) the search keeps around every obstacle's disc, so that a path the
    /// GPU's f32 evaluator finds on a disc's edge is still clear in the f64 answer, and a
    /// mission's re-plans stay clear of what they observed; the answer itself is judged on
    /// the discs as they are. `None`: [`DEFAULT_CLEARANCE_CELLS`].
    pub clearance_m: Option<f64>,
    /// What the search minimises (MODEL.md §21): the travel time, or the energy.
    pub objective: objective::Objective,
    /// On an ensemble (MODEL.md §20), the statistic of the members' arrival times the
    /// search minimises; `None`: the mean. Only for an ensemble.
    pub ensemble: Option<EnsembleObjective>,
}

/// The default clearance, cells: MODEL.md §12's near-boundary band (a path within 1e-3 cells
/// of a disc may be judged either way by two evaluators), which is also what the graph
/// baseline's refinement keeps (`graph::refine::MARGIN_CELLS`); some fifty times the f32
/// evaluator's error in where a moving disc is when a path passes (arrival times carry about
/// 1e-6 relative), and a detour of at most a few tenths of a second.
pub const DEFAULT_CLEARANCE_CELLS: f64 = 1e-3;

impl PlanOptions {
    /// [`PlanOptions::clearance_m`] in `scenario`'s cells.
    pub fn clearance_cells(&self, scenario: &Scenario) -> f64 {
        self.clearance_m
            .map_or(DEFAULT_CLEARANCE_CELLS, |m| m / scenario.domain.cell_size_m)
    }
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            preset: Preset::Auto,
            algorithm: None,
            scheme: None,
            per_annulus: 1,
            population: None,
            iterations: None,
            seed: 0,
            stop: false,
            stop_rule: StopRule::default(),
            search: SearchOptions::default(),
            baseline: Some(GraphSettings::default()),
            reference: ReferenceKind::Auto,
            levelset: LevelSetSettings::default(),
            backend: Backend::Auto,
            warm_starts: Vec::new(),
            clearance_m: None,
            objective: objective::Objective::Time,
            ensemble: None,
        }
    }
}

/// Where the budget came from, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BudgetSource {
    Asked,
    SizedForGpu,
    SizedForCpu,
}

/// What the preset chose: the run's settings and, for a budgeted search, the search's.
#[derive(Debug, Clone)]
pub struct Choice {
    /// The scenario as planned on (the preset may have opened its bearing bounds).
    pub scenario: Scenario,
    pub settings: PlanSettings,
    pub search: Option<SearchSettings>,
    pub init: Init,
    pub budget_source: BudgetSource,
    /// The bearing bounds the preset took from the reference's route, where it did.
    pub bearings_deg: Option<[f64; 2]>,
    /// Whose refined route the bearings and the first seed come from: `graph baseline` or
    /// `level set`; `None` without a reference.
    pub route_from: Option<&'static str>,
}

/// What only the run that made a [`PlanResult`] has; not part of `result.json`.
#[derive(Debug, Clone)]
pub struct PlanDetail {
    pub choice: Choice,
    pub run: RunResult,
    /// The best path traced on the f64 reference (the path `result.json` holds).
    pub trace: PathTrace,
    pub baseline: Option<Baseline>,
    /// The level set's answer, where the reference solved it.
    pub levelset: Option<Exact>,
}

#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    /// An option out of range; the message starts with the option's name.
    #[error("{0}")]
    Option(PlanError),
    #[error("{file}: path.control_points: {cause}")]
    Scheme { file: String, cause: SchemeError },
    #[error("init baseline: needs the graph baseline, which the options skip")]
    InitWithoutBaseline,
    /// An ensemble plan's evaluator does not cost the scenario's members (MODEL.md §20).
    #[error("current.grid.members: {0}")]
    Ensemble(String),
    /// The graph baseline's settings out of range; the message starts with the setting.
    #[error("{0}")]
    Graph(GraphError),
    /// The level set's settings out of range, or its GPU failing, where asked for.
    #[error("level set: {0}")]
    LevelSet(LevelSetError),
    #[error("backend {backend}: {cause}")]
    Backend {
        backend: &'static str,
        cause: GpuError,
    },
    #[error(transparent)]
    Run(PlanError),
    /// The evaluator could not take the search's scenario (the same `m`, so a defect to
    /// report), or the CPU could not re-time the answer.
    #[error("the evaluator: {0}")]
    Confirm(crate::evaluation::EvalError),
}

/// Plans on `scenario` with `options`, on an evaluator of `options.backend`, silently.
pub fn plan(scenario: &Scenario, options: &PlanOptions) -> Result<PlanResult, PlannerError> {
    let mut ev = evaluator(options.backend, scenario)?;
    plan_with(scenario, options, ev.as_mut(), &mut Silent)
}

/// An evaluator of `backend` for `scenario`, its failure a planner error naming the backend.
pub(crate) fn evaluator(
    backend: Backend,
    scenario: &Scenario,
) -> Result<Box<dyn Evaluator>, PlannerError> {
    make_evaluator(backend, scenario).map_err(|cause| PlannerError::Backend {
        backend: backend.name(),
        cause,
    })
}

/// The graph baseline on `scenario` and its reference times, or `None` with a warning to
/// `observer` when there is none to be had (no lattice route, no feasible refinement): a
/// missing baseline must not fail a planner's own run.
pub fn baseline(
    scenario: &Scenario,
    settings: &GraphSettings,
    observer: &mut dyn Observer,
) -> Option<(Baseline, Reference)> {
    observer.stage("graph baseline");
    match crate::planning::graph::baseline(scenario, settings) {
        Ok(b) => match b.reference() {
            Some(r) => Some((b, r)),
            None => {
                observer.warning("the graph baseline found no feasible path; no gap is reported");
                None
            }
        },
        Err(e) => {
            observer.warning(&format!("{e}; no gap is reported"));
            None
        }
    }
}

/// `points` (control points of a reference at the scenario's fixed speed) with the speed
/// gene `v` appended to each, where speed is a gene; else as they are.
fn with_speeds(scenario: &Scenario, points: &[f64], v: f64) -> Vec<f64> {
    if scenario.endurance.speed_range_mps.is_none() {
        return points.to_vec();
    }
    let d = scenario.dims() - 1;
    points
        .chunks(d)
        .flat_map(|p| p.iter().copied().chain([v]))
        .collect()
}

/// `scenario` with its speed genes held at `V_max` where nothing can be gained below it:
/// for the time without a battery a path is fastest at full speed on every segment (the
/// ground speed grows with `V`), so the search keeps the fixed-speed problem's dimensions.
fn pinned(scenario: &Scenario, objective: Objective) -> Scenario {
    let mut s = scenario.clone();
    let e = &mut s.endurance;
    if let (Objective::Time, None, Some([_, top])) = (objective, e.battery_wh, e.speed_range_mps) {
        e.speed_range_mps = Some([top, top]);
    }
    s
}

/// The speed a reference's route seeds the search at: `V_max` for the time; for the energy
/// still water's best, `V* = (P_h / 2k)^(1/3)`, or the straight line's speed to the deadline
/// where that is faster (MODEL.md §21), held to the range.
fn seed_speed(scenario: &Scenario, objective: Objective) -> f64 {
    let e = &scenario.endurance;
    let Some([lo, hi]) = e.speed_range_mps else {
        return scenario.speed_mps;
    };
    match (objective, e.power) {
        (Objective::Energy, Some(p)) if p.k > 0.0 => {
            let best = (p.hotel_w / (2.0 * p.k)).cbrt();
            let on_time = e
                .deadline_s
                .map_or(0.0, |d| scenario.straight_distance_m() / d);
            best.max(on_time).clamp(lo, hi)
        }
        _ => hi,
    }
}

/// [`plan`] on the evaluator `ev` (made for `scenario`), telling `observer` how it goes.
pub fn plan_with(
    scenario: &Scenario,
    options: &PlanOptions,
    ev: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<PlanResult, PlannerError> {
    let (mut result, detail) = plan_detailed(scenario, options, ev, observer)?;
    result.detail = Some(Box::new(detail));
    Ok(result)
}

/// [`plan_with`], with the detail beside the result rather than in it.
pub(crate) fn plan_detailed(
    scenario: &Scenario,
    options: &PlanOptions,
    ev: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<(PlanResult, PlanDetail), PlannerError> {
    if options.search.init == Some(Init::Baseline) && options.baseline.is_none() {
        return Err(PlannerError::InitWithoutBaseline);
    }
    let ensemble = ensemble_objective(scenario, options, ev)?;
    let clearance = options.clearance_cells(scenario);
    crate::model::setting::require(
        clearance.is_finite() && clearance >= 0.0,
        "clearance",
        "metres >= 0",
        options.clearance_m.unwrap_or(clearance),
    )
    .map_err(|e| PlannerError::Option(e.into()))?;
    let objective = options.objective;
    objective
        .check(scenario)
        .map_err(|e| PlannerError::Option(e.into()))?;
    // Where speed is a gene the references fly at V_max, the fastest (MODEL.md §21), with
    // no battery or deadline: the time-optimal reference, whose routes seed the search at
    // that speed.
    // On an ensemble they are the members' mean current's (MODEL.md §20).
    let refs = References::of(&mean_scenario(scenario).at_top_speed(), options, observer)?;
    let routes = refs.routes();
    // A software adapter (lavapipe) is slower than the CPU evaluator: only a hardware GPU
    // earns the larger budget.
    let gpu = ev.hardware_gpu();
    let route = routes.first().map(|r| (r.0, r.1));
    let mut choice = choose(
        &pinned(scenario, objective),
        options,
        gpu,
        route,
        refs.spent(),
    )?;
    observer.chose(&choice);
    if let Some(search) = &mut choice.search {
        if choice.init == Init::Baseline {
            let v = seed_speed(scenario, objective);
            search.seeds = (routes.iter())
                .map(|r| with_speeds(scenario, &r.2.control_points, v))
                .collect();
        }
        search.seeds.extend(options.warm_starts.iter().cloned());
    }
    let run = run_choice(scenario, &choice, &mut Costed::new(ev, objective), observer)?;
    let Answer {
        run,
        confirmation,
        trace,
        members,
    } = answer(scenario, &choice, run, ev.describe(), options, ensemble)?;
    let mut result = PlanResult::new(
        &choice.scenario,
        ScenarioId::of(scenario),
        ev.describe(),
        &run,
        &trace,
    );
    result.confirmation = Some(confirmation);
    if let (Some(o), Some(each)) = (ensemble, &members) {
        let mut record = EnsembleRecord::of(o, each, scenario.endurance.deadline_s);
        record.mean_current_route_s = routes.first().and_then(|r| {
            let v = seed_speed(scenario, objective);
            route_in_members(scenario, o, &with_speeds(scenario, &r.2.control_points, v))
        });
        result.ensemble = Some(record);
    }
    result.settings.objective = (objective != Objective::Time).then(|| objective.name().into());
    result.forecast_coverage = scenario
        .current
        .grid
        .as_ref()
        .and_then(|g| g.coverage(result.travel_time_s.unwrap_or(0.0)));
    if let Some(c) = &result.forecast_coverage {
        for w in c.warnings("the plan") {
            observer.warning(&w);
        }
    }
    let e = &scenario.endurance;
    if ensemble.is_some() {
        // No gap: the references are the mean current's; the ensemble record has the
        // objective of their route in the members.
    } else if objective != Objective::Time {
        // No gap: the references minimise the time, not the energy (`--objective` says so).
    } else if e.speed_range_mps.is_some() && (e.battery_wh.is_some() || e.deadline_s.is_some()) {
        // The references fly at V_max with no battery or deadline: another problem.
        observer.warning(
            "no gap is reported: the references fly at vehicle.speed_range_mps's top speed \
             without the battery or deadline this plan meets",
        );
    } else {
        result.gap = refs.gap(options.reference, run.best.cost_s, observer);
    }
    let detail = PlanDetail {
        choice,
        run,
        trace,
        baseline: refs.baseline.map(|b| b.0),
        levelset: refs.exact,
    };
    Ok((result, detail))
}

/// The ensemble objective a plan on `scenario` minimises, set on `ev`: `None` for one
/// current. Errors: an ensemble objective without an ensemble, the energy on one, or an
/// evaluator that does not cost the scenario's members.
fn ensemble_objective(
    scenario: &Scenario,
    options: &PlanOptions,
    ev: &mut dyn Evaluator,
) -> Result<Option<EnsembleObjective>, PlannerError> {
    let option = |ok: bool, expected: &'static str, got: String| {
        crate::model::setting::require(ok, "objective", expected, got)
            .map_err(|e| PlannerError::Option(e.into()))
    };
    let Some(members) = scenario.current.members.as_ref().map(|m| m.len()) else {
        let asked = options.ensemble.map(|o| o.name()).unwrap_or_default();
        option(
            options.ensemble.is_none(),
            "time or energy: mean, worst, pQ and cvarQ need an ensemble (current.grid.members, \
             MODEL.md §20)",
            asked,
        )?;
        return Ok(None);
    };
    option(
        options.objective == Objective::Time,
        "mean, worst, pQ or cvarQ of the members' arrival times on an ensemble (MODEL.md §20)",
        options.objective.name().into(),
    )?;
    let o = options.ensemble.unwrap_or(EnsembleObjective::Mean);
    if ev.members() != members || !ev.set_ensemble_objective(o) {
        return Err(PlannerError::Ensemble(format!(
            "the evaluator costs {} member(s); the scenario's ensemble has {members}",
            ev.members()
        )));
    }
    Ok(Some(o))
}

/// The answer on the f64 CPU reference (see [`confirm`]), its path traced, and on an
/// ensemble each member's evaluation of it: the trace's times are then the members' mean
/// arrival at each point.
struct Answer {
    run: RunResult,
    confirmation: Confirmation,
    trace: PathTrace,
    members: Option<Vec<Evaluation>>,
}

/// The run's [`Answer`].
fn answer(
    scenario: &Scenario,
    choice: &Choice,
    run: RunResult,
    searched_on: String,
    options: &PlanOptions,
    ensemble: Option<EnsembleObjective>,
) -> Result<Answer, PlannerError> {
    let objective = options.objective;
    let Some(o) = ensemble else {
        let mut reference = CpuEvaluator::new(scenario);
        let mut costed = Costed::new(&mut reference, objective);
        let (run, c) = confirm(scenario, &mut costed, choice, run, searched_on, options)?;
        let trace = reference.trace(&run.best_points);
        return Ok(Answer {
            run,
            confirmation: c,
            trace,
            members: None,
        });
    };
    let missing = || PlannerError::Ensemble("the scenario has no members".into());
    let mut reference = ensemble_evaluator(Backend::Cpu, scenario, o)
        .map_err(|cause| PlannerError::Backend {
            backend: "cpu",
            cause,
        })?
        .ok_or_else(missing)?;
    let mut costed = Costed::new(&mut reference, objective);
    let (run, c) = confirm(scenario, &mut costed, choice, run, searched_on, options)?;
    let (trace, each) = trace_members(scenario, &run.best_points).ok_or_else(missing)?;
    Ok(Answer {
        run,
        confirmation: c,
        trace,
        members: Some(each),
    })
}

/// The objective `o` of control points `points` timed in each member of `scenario`, where
/// it is feasible in all.
fn route_in_members(scenario: &Scenario, o: EnsembleObjective, points: &[f64]) -> Option<f64> {
    let (_, each) = trace_members(scenario, points)?;
    let mut times: Vec<f64> = (each.iter())
        .map(|e| e.feasible().then_some(e.travel_time_s).flatten())
        .collect::<Option<_>>()?;
    Some(o.of(&mut times))
}

/// The search (or the paper's run) the preset chose, on the evaluator given the preset's
/// scenario (its discs wider by the clearance) and given the caller's back after, the
/// observer told of its progress.
fn run_choice(
    scenario: &Scenario,
    choice: &Choice,
    ev: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<RunResult, PlannerError> {
    let searching = choice.search.is_some();
    let steps = match &choice.search {
        Some(s) => s.budget,
        None => choice.settings.iterations as u64 + 1,
    };
    observer.start(
        steps,
        if searching {
            "evaluations"
        } else {
            "iterations"
        },
    );
    let mut on_iteration = |r: &IterationRecord| {
        let position = if searching {
            r.evaluations
        } else {
            r.iteration as u64 + 1
        };
        observer.progress(position, r.best_cost_s)
    };
    // The evaluator searches on the preset's scenario (its discs wider by the clearance),
    // and is given the caller's back after.
    let searched = ev
        .set_scenario(&choice.scenario)
        .map_err(PlannerError::Confirm);
    let run = searched.and_then(|()| {
        match &choice.search {
            None => opt::plan(&choice.scenario, &choice.settings, ev, &mut on_iteration),
            Some(s) => opt::search(&choice.scenario, s, ev, &mut on_iteration),
        }
        .map_err(PlannerError::Run)
    });
    let restored = ev.set_scenario(scenario).map_err(PlannerError::Confirm);
    observer.finish();
    for w in ev.take_warnings() {
        observer.warning(&w);
    }
    let run = run?;
    restored?;
    Ok(run)
}

/// A plan's references: the level set and the graph baseline, where they ran.
struct References {
    exact: Option<Exact>,
    baseline: Option<(Baseline, Reference)>,
}

impl References {
    /// What `options.reference` asks of `scenario`; nothing where `options.baseline` is
    /// `None`. In 3-D the baseline is the graph over depth layers.
    fn of(
        scenario: &Scenario,
        options: &PlanOptions,
        observer: &mut dyn Observer,
    ) -> Result<References, PlannerError> {
        let graph = options.baseline.as_ref();
        if let Some(g) = graph {
            g.validate(scenario).map_err(PlannerError::Graph)?;
        }
        let exact = match graph {
            Some(_) if solves_levelset(scenario, options.reference) => {
                levelset_reference(scenario, options, observer)?
            }
            _ => None,
        };
        let confirmed = (exact.as_ref()).is_some_and(|x| x.confirmed.is_some());
        // Auto takes the level set's confirmed path in place of the baseline where it has one.
        let graph_too = !(options.reference == ReferenceKind::Auto && confirmed);
        let baseline = graph
            .filter(|_| graph_too)
            .and_then(|g| baseline(scenario, g, observer));
        Ok(References { exact, baseline })
    }

    /// The references' names, refined routes and spline fits, the faster first.
    fn routes(&self) -> Vec<(&'static str, &TimedPath, &TimedPath)> {
        let mut routes: Vec<(&'static str, &TimedPath, &TimedPath)> = Vec::new();
        if let Some((b, _)) = &self.baseline {
            routes.push(("graph baseline", &b.refined, &b.spline));
        }
        if let Some(c) = (self.exact.as_ref()).and_then(|x| x.confirmed.as_ref()) {
            routes.push(("level set", &c.refined, &c.spline));
        }
        routes.sort_by(|a, b| a.1.cost_s().total_cmp(&b.1.cost_s()));
        routes
    }

    /// The level set's work, where it took the baseline's place: what the budget counts.
    fn spent(&self) -> u64 {
        match (&self.exact, &self.baseline) {
            (Some(x), None) => x.node_stages,
            _ => 0,
        }
    }

    /// The gap of `cost_s`: to `T*` where the level set is the reference (under `Auto`
    /// only where its path was confirmed: else the baseline ran, and is), a plan below it
    /// by more than its estimate told to `observer` as a defect; else to the baseline.
    fn gap(
        &self,
        reference: ReferenceKind,
        cost_s: f64,
        observer: &mut dyn Observer,
    ) -> Option<GapRecord> {
        let graph = self.baseline.as_ref().map(|b| &b.1);
        let to_levelset = self.exact.as_ref().filter(|x| {
            reference == ReferenceKind::LevelSet || x.confirmed.is_some() || graph.is_none()
        });
        match (reference, to_levelset) {
            (ReferenceKind::None, _) => None,
            (_, Some(x)) => {
                let gap = GapRecord::levelset(x.fine.time_s, x.error_estimate_s, cost_s);
                if gap.below_the_optimum() {
                    observer.warning(&format!(
                        "the plan is faster than the level set's T* by more than its error \
                         estimate ({}): a defect of one of them; please report it with this \
                         scenario",
                        gap.describe()
                    ));
                }
                Some(gap)
            }
            (_, None) => graph.map(|r| GapRecord::new(r, cost_s)),
        }
    }
}

/// Whether `reference` solves the level set on `scenario`: asked for, or `Auto` on a
/// time-varying 2-D scenario.
fn solves_levelset(scenario: &Scenario, reference: ReferenceKind) -> bool {
    match reference {
        ReferenceKind::LevelSet => true,
        ReferenceKind::Auto => scenario.depth.is_none() && scenario.is_time_varying(),
        ReferenceKind::Graph | ReferenceKind::None => false,
    }
}

/// The level set on `scenario` as the plan's reference. Asked for, settings out of range or
/// a failing GPU are errors and an unreachable goal a warning; under `Auto` every failure
/// is a warning, and the graph baseline takes its place.
fn levelset_reference(
    scenario: &Scenario,
    options: &PlanOptions,
    observer: &mut dyn Observer,
) -> Result<Option<Exact>, PlannerError> {
    let asked = options.reference == ReferenceKind::LevelSet;
    if let Err(e) = options.levelset.validate(scenario) {
        if asked {
            return Err(PlannerError::LevelSet(LevelSetError::Setting(e)));
        }
        observer.warning(&format!(
            "the level set's {e}; the graph baseline is the reference instead"
        ));
        return Ok(None);
    }
    observer.stage("level set (the least time T*, its error estimate and its path confirmed)");
    match levelset::solve(scenario, &options.levelset) {
        Ok(x) => {
            if let Some(why) = &x.unconfirmed {
                observer.warning(&format!("the level set's path: {why}"));
            }
            Ok(Some(x))
        }
        Err(e) if asked && !e.is_unreachable() => Err(PlannerError::LevelSet(e)),
        Err(e) => {
            let instead = if asked {
                "no gap to T* is reported"
            } else {
                "the graph baseline is the reference instead"
            };
            observer.warning(&format!("level set: {e}; {instead}"));
            Ok(None)
        }
    }
}

/// The answer is the f64 reference's, whatever evaluator searched: MODEL.md §12 lets the
/// GPU's f32 decide a path on an obstacle's edge either way, but not the path a user flies.
/// The run's ranked candidates are re-timed by `reference`, the CPU evaluator of `scenario`
/// (the discs as they are, no clearance), and the first it finds feasible, in the search's
/// order, is the answer with the CPU's evaluation; when it finds none, the search's best
/// with the CPU's verdict. On the CPU the search's best always stands: its clearance only
/// made the search stricter, and its time does not depend on the discs.
fn confirm(
    scenario: &Scenario,
    reference: &mut dyn Evaluator,
    choice: &Choice,
    mut run: RunResult,
    searched_on: String,
    options: &PlanOptions,
) -> Result<(RunResult, Confirmation), PlannerError> {
    let enc = Encoding::new(&choice.scenario, run.settings.scheme).map_err(|cause| {
        PlannerError::Scheme {
            file: scenario.name.clone(),
            cause,
        }
    })?;
    let n = run.best_points.len();
    let k = run.finalists.len().max(1);
    let mut points = vec![0.0; n * k];
    for (g, p) in run.finalists.iter().zip(points.chunks_mut(n)) {
        enc.to_points(g, p);
    }
    if run.finalists.is_empty() {
        points.copy_from_slice(&run.best_points);
    }
    let mut evals = vec![Evaluation::UNEVALUATED; k];
    reference
        .evaluate(&points, &mut evals)
        .map_err(PlannerError::Confirm)?;
    let chosen = evals.iter().position(|e| e.feasible()).unwrap_or(0);
    let search_best_confirmed = chosen == 0 && evals[0].feasible() == run.best.feasible();
    if let Some(g) = run.finalists.get(chosen) {
        run.best_genes = g.clone();
    }
    run.best_points = points[chosen * n..(chosen + 1) * n].to_vec();
    run.best = evals[chosen];
    Ok((
        run,
        Confirmation {
            searched_on,
            confirmed_on: "cpu (f64)".into(),
            candidates: k,
            search_best_confirmed,
            clearance_cells: options.clearance_cells(scenario),
        },
    ))
}

/// The preset's choice on `scenario` with `options`: the paper's single run, or a budgeted
/// search (`gpu`: a hardware GPU evaluates, which earns a larger budget).
fn choose(
    scenario: &Scenario,
    options: &PlanOptions,
    gpu: bool,
    route: Option<(&'static str, &TimedPath)>,
    spent_node_stages: u64,
) -> Result<Choice, PlannerError> {
    let auto = options.preset == Preset::Auto;
    let have_baseline = route.is_some();
    // The open scheme needs the baseline's route for its bearings; without it the paper's
    // annuli give random starts more structure.
    let scheme = options.scheme.unwrap_or(if auto && have_baseline {
        Scheme::Open
    } else {
        Scheme::Asd {
            per_annulus: options.per_annulus,
        }
    });
    let mut scenario = scenario.clone();
    // The search's discs are wider by the clearance (the radius is 2 sigma).
    let clearance = options.clearance_cells(&scenario);
    for o in &mut scenario.obstacles {
        o.sigma += clearance / 2.0;
    }
    let mut bearings_deg = None;
    if auto && options.scheme.is_none() && have_baseline {
        let points = route.map(|r| r.1.trace.points.as_slice());
        scenario.path.theta_deg = preset::route_bearings(&scenario, points);
        bearings_deg = Some(scenario.path.theta_deg);
    }
    let algorithm = match (&options.algorithm, options.preset) {
        (Some(a), _) => a.clone(),
        (None, Preset::Auto) => Algorithm::Qpso(QpsoParams::default()),
        (None, Preset::Paper) => Algorithm::Ga(GaParams::default()),
    };
    let (pop, iters) = if auto { AUTO_SIZE } else { PAPER_SIZE };
    let settings = PlanSettings {
        algorithm,
        scheme,
        population: options.population.unwrap_or(pop),
        iterations: options.iterations.unwrap_or(iters),
        seed: options.seed,
        stop: options.stop,
        stop_rule: options.stop_rule,
    };
    settings.validate().map_err(PlannerError::Option)?;
    Encoding::new(&scenario, settings.scheme).map_err(|cause| PlannerError::Scheme {
        file: (scenario.source_file.as_ref())
            .map_or(scenario.name.clone(), |p| p.display().to_string()),
        cause,
    })?;
    let so = &options.search;
    // Seeded from the baseline only where there is one (none where it found no route).
    let init = so.init.unwrap_or(if auto && have_baseline {
        Init::Baseline
    } else {
        Init::Random
    });
    let budget_source = match so.budget {
        Some(_) => BudgetSource::Asked,
        None if gpu => BudgetSource::SizedForGpu,
        None => BudgetSource::SizedForCpu,
    };
    if !auto && !so.any() {
        return Ok(Choice {
            scenario,
            settings,
            search: None,
            init,
            budget_source,
            bearings_deg,
            route_from: route.map(|r| r.0),
        });
    }
    let one_run = (settings.population * (settings.iterations + 1)) as u64;
    let budget = so.budget.unwrap_or(if auto {
        preset::auto_budget_after(&scenario, gpu, spent_node_stages)
    } else {
        one_run
    });
    let search = SearchSettings {
        budget,
        islands: so.islands.unwrap_or(if auto {
            preset::auto_islands(budget, one_run)
        } else {
            1
        }),
        // Migration pulls every island into one basin: on the bundled scenarios QPSO-ASD
        // found the best basin on 3 of 3 seeds without it, 1 of 3 with it every 10
        // generations (docs/PERFORMANCE.md), so it is there to be asked for.
        migrate_every: so.migrate_every.unwrap_or(0),
        // A budget larger than one run is spent on restarts unless asked otherwise.
        restarts: so
            .restarts
            .unwrap_or(auto || so.budget.is_some_and(|b| b > one_run)),
        polish: so.polish.unwrap_or(auto),
        polish_share: 0.2,
        polish_candidates: 8,
        // A third of an island's epoch.
        epoch_polish: (settings.population * (settings.iterations + 1) / 3) as u64,
        seeds: Vec::new(),
        base: settings.clone(),
    };
    search.validate().map_err(PlannerError::Option)?;
    Ok(Choice {
        scenario,
        settings,
        search: Some(search),
        init,
        budget_source,
        bearings_deg,
        route_from: route.map(|r| r.0),
    })
}
