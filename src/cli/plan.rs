//! `asdplan plan`: one planner run (`asdplan::planning::plan`), or the graph baseline alone.

use asdplan::evaluation::ensemble::EnsembleObjective;
use asdplan::planning::objective::Objective;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, anyhow, bail};
use clap::Args;

use asdplan::Scenario;
use asdplan::model::scenario::ScenarioId;
use asdplan::output::hms;
use asdplan::output::report::{self, GraphResultFile};
use asdplan::output::{self, json_text};
use asdplan::planning::graph::Baseline;
use asdplan::planning::levelset::{self, LevelSetError};
use asdplan::planning::opt::{Algorithm, RunResult, StopRule};
use asdplan::planning::{
    self, BudgetSource, Choice, Init, Observer as _, PlanOptions, PlanResult, PlannerError,
    ReferenceKind, SearchOptions,
};

use super::args::{
    InitArg, Preset, ReferenceArg, ReferenceArgs, RunArgs, SchemeArg, SearchArgs,
    plan_algorithm_names,
};
use super::settings::{on_needed_frames, one_current_for};
use super::{NoFeasiblePath, Progress, emit, make_evaluator};

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// An optimizer of the registry (`ga`, `qpso`, `cmaes`), or, for `plan` alone, `graph` (the
    /// deterministic baseline every result is compared with) or `levelset` (the least time
    /// `T*` by the level-set method, MODEL.md §18, with its optimal path). Default: the
    /// preset's (`auto`: qpso; `paper`: ga).
    #[arg(long, value_parser = plan_algorithm_names())]
    pub algo: Option<String>,
    /// Control-point scheme (MODEL.md §7). Default: the preset's (`auto`: open, FS with room
    /// to go round, between the bearings of the baseline's route; `paper`: asd).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Print the result's JSON instead of the summary (`plan`: result.json; `mission`:
    /// mission.json).
    #[arg(long, help_heading = "Backend and output")]
    pub json: bool,
    /// Room kept around every obstacle's disc while searching, metres (default: 1e-3 cells,
    /// MODEL.md §12's near-boundary band). The answer is judged by the f64 CPU evaluator on
    /// the discs as they are, so it stays clear whichever backend searched; a mission's
    /// re-plans keep this room around the obstacles they observed.
    #[arg(long, value_name = "METRES", help_heading = "Search")]
    pub clearance: Option<f64>,
    /// What the search minimises: `time` (the default), `energy` (MODEL.md §21; needs
    /// `[vehicle.power]`, within `mission.deadline_s` and `vehicle.battery_wh` where given;
    /// `best_cost_s` is then in Wh and no gap is reported), `pareto` (the time–energy
    /// front); on an ensemble (MODEL.md §20) a statistic of the members' arrival times:
    /// `mean` (the default there), `worst`, `pQ` (the ceil(Q M / 100)-th smallest) or
    /// `cvarQ` (the mean of the ceil((100 - Q) M / 100) largest), Q in 1..99.
    #[arg(long, value_parser = parse_objective, value_name = "OBJECTIVE", help_heading = "Search")]
    pub objective: Option<ObjectiveArg>,
    #[command(flatten)]
    pub refs: ReferenceArgs,
}

/// `--objective`, in every command that takes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectiveArg {
    Time,
    Energy,
    /// The time–energy front: the fastest and the least-energy plans and the least energy
    /// within deadlines between them (`front.json`, `front.svg`).
    Pareto,
    /// A statistic of an ensemble's arrival times (MODEL.md §20).
    Ensemble(EnsembleObjective),
}

impl ObjectiveArg {
    /// The objective's name as given.
    pub fn name(self) -> String {
        match self {
            ObjectiveArg::Time => "time".into(),
            ObjectiveArg::Energy => "energy".into(),
            ObjectiveArg::Pareto => "pareto".into(),
            ObjectiveArg::Ensemble(o) => o.name(),
        }
    }

    /// Checks it against `scenario`: an ensemble's statistic only on an ensemble, and on an
    /// ensemble nothing else.
    pub fn check(objective: Option<ObjectiveArg>, scenario: &Scenario) -> Result<()> {
        let ensemble = scenario.current.members.is_some();
        match objective {
            Some(ObjectiveArg::Ensemble(o)) if !ensemble => bail!(
                "--objective {}: the scenario is not an ensemble (current.grid.members, \
                 MODEL.md §20)",
                o.name()
            ),
            Some(o @ (ObjectiveArg::Time | ObjectiveArg::Energy | ObjectiveArg::Pareto))
                if ensemble =>
            {
                bail!(
                    "--objective {}: on an ensemble (MODEL.md §20) the objective is mean, worst, \
                     pQ or cvarQ of the members' arrival times",
                    o.name()
                )
            }
            _ => Ok(()),
        }
    }
}

/// `--objective`'s values: `time`, `energy`, `pareto`, `mean`, `worst`, `pQ`, `cvarQ`.
pub fn parse_objective(s: &str) -> Result<ObjectiveArg, String> {
    match s {
        "time" => Ok(ObjectiveArg::Time),
        "energy" => Ok(ObjectiveArg::Energy),
        "pareto" => Ok(ObjectiveArg::Pareto),
        _ => EnsembleObjective::parse(s)
            .map(ObjectiveArg::Ensemble)
            .ok_or_else(|| {
                "expected time, energy or pareto, or on an ensemble mean, worst, pQ or cvarQ \
             (Q an integer in 1..99)"
                    .into()
            }),
    }
}

impl PlanArgs {
    /// The library's options for these flags, checked (errors name the flag): every
    /// optimizer's flags are checked, whichever runs, so a bad value is an error that the
    /// choice of optimizer does not hide.
    pub(super) fn options(&self, scenario: &Scenario) -> Result<PlanOptions> {
        ObjectiveArg::check(self.objective, scenario)?;
        let sa = &self.search;
        if self.refs.no_baseline && sa.init == Some(InitArg::Baseline) {
            bail!("--init baseline: needs the graph baseline, which --no-baseline skips");
        }
        self.run.algorithms(&Algorithm::builtin_names(), false)?;
        let preset = match sa.preset {
            Preset::Auto => planning::Preset::Auto,
            Preset::Paper => planning::Preset::Paper,
        };
        let name = self.algo.as_deref().unwrap_or(preset.algorithm_name());
        let p = &self.run.planner;
        Ok(PlanOptions {
            preset,
            algorithm: Some(p.algorithm(name)?),
            scheme: self.scheme.map(|s| p.scheme(s)),
            per_annulus: p.per_annulus,
            population: p.pop,
            iterations: p.iters,
            seed: self.run.seed,
            stop: self.run.stop.unwrap_or(false),
            stop_rule: StopRule {
                window: p.window,
                tol: p.tol,
            },
            search: SearchOptions {
                budget: sa.budget,
                islands: sa.islands,
                migrate_every: sa.migrate_every,
                restarts: sa.restarts,
                polish: sa.polish,
                init: sa.init.map(|i| match i {
                    InitArg::Random => Init::Random,
                    InitArg::Baseline => Init::Baseline,
                }),
            },
            clearance_m: self.clearance,
            objective: match self.objective {
                Some(ObjectiveArg::Energy) => Objective::Energy,
                // The front sets each plan's objective itself.
                _ => Objective::Time,
            },
            ensemble: match self.objective {
                Some(ObjectiveArg::Ensemble(o)) => Some(o),
                _ => None,
            },
            baseline: if self.refs.no_baseline {
                None
            } else {
                Some(self.refs.graph.checked(scenario)?)
            },
            reference: match self.refs.reference {
                ReferenceArg::Auto => ReferenceKind::Auto,
                ReferenceArg::Graph => ReferenceKind::Graph,
                ReferenceArg::Levelset => ReferenceKind::LevelSet,
                ReferenceArg::None => ReferenceKind::None,
            },
            levelset: self.refs.levelset.settings(self.run.backend()),
            backend: self.run.backend(),
            warm_starts: Vec::new(),
        })
    }
}

/// The library's planner error, with the flag named where an option was out of range.
pub(super) fn flag_error(e: PlannerError) -> anyhow::Error {
    match e {
        PlannerError::Option(e) => anyhow!("--{e}"),
        PlannerError::Graph(e) => anyhow!("--{e}"),
        PlannerError::LevelSet(LevelSetError::Setting(e)) => anyhow!("--{e}"),
        e => e.into(),
    }
}

/// The `auto` preset's choice, in words; `asked`: whether `--algo` and `--scheme` were given
/// (the preset then ran what was asked rather than choosing it).
fn described(choice: &Choice, asked: (bool, bool)) -> String {
    let Some(search) = &choice.search else {
        return String::new();
    };
    let label = choice.settings.label();
    let what = match asked {
        (false, false) => format!("chose {label}"),
        (true, true) => format!("ran {label} as asked"),
        (true, false) => format!("ran {label} (the optimizer as asked, its own scheme)"),
        (false, true) => format!("ran {label} (the scheme as asked, its own optimizer)"),
    };
    format!(
        "preset auto {what}, {} of {}, budget {} evaluations ({}), init {}, \
         {}, restarts {}, polish {}{}\n",
        match search.islands {
            1 => "1 island".to_string(),
            k => format!("{k} islands"),
        },
        choice.settings.population,
        search.budget,
        match choice.budget_source {
            BudgetSource::Asked => "as asked",
            BudgetSource::SizedForGpu => "sized for a hardware GPU",
            BudgetSource::SizedForCpu => "sized for two CPU cores",
        },
        match (choice.init, choice.route_from) {
            (Init::Baseline, Some("level set")) => "level set (its confirmed path)",
            (Init::Baseline, _) => "baseline",
            (Init::Random, _) => "random",
        },
        match search.migrate_every {
            0 => "no migration".to_string(),
            g => format!("migration every {g} generations"),
        },
        if search.restarts { "on" } else { "off" },
        if search.polish {
            format!(
                "on (L-BFGS then CMA-ES: each epoch's best, then up to the {} best distinct)",
                search.polish_candidates
            )
        } else {
            "off".to_string()
        },
        match choice.bearings_deg {
            Some([lo, hi]) => format!(", bearings {lo:.0}..{hi:.0} deg"),
            None => String::new(),
        }
    )
}

pub fn run(a: PlanArgs) -> Result<()> {
    let started = Instant::now();
    if a.algo.as_deref() == Some("graph") {
        return graph_plan(&a);
    }
    if a.algo.as_deref() == Some("levelset") {
        return levelset_plan(&a, started);
    }
    if a.objective == Some(ObjectiveArg::Pareto) {
        return front_plan(&a, started);
    }
    if a.refs.levelset.given()
        && matches!(a.refs.reference, ReferenceArg::Graph | ReferenceArg::None)
    {
        bail!(
            "--resolution and --max-time are the level set's: give them with --algo levelset or \
             --reference levelset (or auto, where the scenario is time-varying)"
        );
    }
    let (scenario, (file, ev)) = on_needed_frames(&a.scenario, |scenario| {
        if a.refs.levelset.given() && a.refs.reference.resolved(scenario) != ReferenceArg::Levelset
        {
            bail!(
                "--resolution and --max-time are the level set's: give them with --algo \
                 levelset or --reference levelset (auto takes the graph baseline on this \
                 scenario, where nothing changes with time)"
            );
        }
        let options = a.options(scenario)?;
        // The reference's settings are checked before the plan runs, not after.
        if a.refs.reference == ReferenceArg::Levelset {
            (options.levelset.validate(scenario)).map_err(|e| anyhow!("--{e}"))?;
        }
        let mut ev = make_evaluator(a.run.backend(), scenario)?;
        let asked = (a.algo.is_some(), a.scheme.is_some());
        let mut observer =
            Progress::new(a.run.quiet || a.json).saying_the_choice(move |c| described(c, asked));
        let file = planning::plan_with(scenario, &options, ev.as_mut(), &mut observer)
            .map_err(flag_error)?;
        Ok((file, ev))
    })?;
    let Some(detail) = &file.detail else {
        bail!("the planner returned no detail of its run");
    };
    let exact = detail.levelset.as_ref();
    let written = a
        .run
        .out
        .as_deref()
        .map(|dir| {
            let files = report::plan_artifacts(&scenario, &file, detail, exact);
            output::write_listed(dir, &files)
        })
        .transpose()?;
    let text = if a.json {
        json_text(&file)
    } else {
        // Said on stderr before the search; here only when --quiet kept it from there.
        let preset = if a.search.preset == Preset::Auto && a.run.quiet {
            described(&detail.choice, (a.algo.is_some(), a.scheme.is_some()))
        } else {
            String::new()
        };
        let mut t = preset;
        t += &summary(&scenario, &detail.run, &file, ev.describe(), written);
        t += &format!(
            "command: {:.2} s wall in all (the planner's {:.2} s, the reference and the files included)\n",
            started.elapsed().as_secs_f64(),
            detail.run.wall_s
        );
        t
    };
    emit(None, &text)?;
    if !file.feasible {
        return Err(NoFeasiblePath(format!(
            "the best candidate fails by {}",
            file.reason.map_or("unevaluated", |f| f.as_str())
        ))
        .into());
    }
    Ok(())
}

/// `plan --objective pareto`: the time–energy front (`planning::front`), written as
/// `front.json` and its figure; exit 3 where even the fastest plan is infeasible.
fn front_plan(a: &PlanArgs, started: Instant) -> Result<()> {
    if a.algo.as_deref() == Some("graph") {
        bail!("--objective pareto: the front is searched by an optimizer (ga, qpso or cmaes)");
    }
    let (scenario, front) = on_needed_frames(&a.scenario, |scenario| {
        let options = a.options(scenario)?;
        Objective::Energy
            .check(scenario)
            .map_err(|e| anyhow!("--{e}"))?;
        let mut ev = make_evaluator(a.run.backend(), scenario)?;
        let mut observer = Progress::new(a.run.quiet || a.json);
        planning::front::pareto(scenario, &options, ev.as_mut(), &mut observer).map_err(flag_error)
    })?;
    let text = json_text(&front);
    let written = a
        .run
        .out
        .as_deref()
        .map(|dir| {
            let title = format!("{}: the time-energy front", scenario.name);
            let svg = asdplan::output::plot::front_svg(&title, &planning::front::curve(&front));
            let files = asdplan::output::plot::with_pngs(vec![
                asdplan::output::Artifact::new("front.json", text.clone()),
                asdplan::output::Artifact::new("front.svg", svg),
            ]);
            output::write_listed(dir, &files)
        })
        .transpose()?;
    let out = if a.json {
        text
    } else {
        let mut t = String::from("time-energy front (MODEL.md §21):\n");
        for p in &front.points {
            t += &format!(
                "  {:>12.1} s  {:>10.2} Wh  ({}{})\n",
                p.travel_time_s,
                p.energy_wh,
                p.objective,
                p.deadline_s
                    .map_or(String::new(), |d| format!(" within {d:.0} s")),
            );
        }
        if let Some(w) = written {
            t += &format!("wrote {w}\n");
        }
        t += &format!(
            "command: {:.2} s wall in all ({} plans, {} evaluations)\n",
            started.elapsed().as_secs_f64(),
            front.plans,
            front.evaluations
        );
        t
    };
    emit(None, &out)?;
    if front.points.is_empty() {
        return Err(NoFeasiblePath("not even the fastest plan is feasible".into()).into());
    }
    Ok(())
}

/// When the run converged, in the units of its convergence figure: a run of the paper's
/// generation (MODEL.md §10); a budgeted search's record (generations, then the polish's
/// steps) from which its best was within the stopping rule's tolerance of the final one.
fn convergence(result: &RunResult) -> String {
    let t = result.convergence_generation;
    let at = result.convergence_record().map(|r| r.evaluations);
    match (&result.search, at) {
        (Some(st), Some(e)) => {
            let step = if t < st.generations {
                format!("generation {t} of {}", st.generations)
            } else {
                format!(
                    "polish step {} of {}, after {} generations",
                    t - st.generations + 1,
                    result.history.len() - st.generations,
                    st.generations
                )
            };
            format!(
                "within {:.0e} of the final best from evaluation {e} ({step})",
                result.settings.stop_rule.tol
            )
        }
        (None, Some(e)) => format!("convergence generation {t} (evaluation {e})"),
        (_, None) => format!("convergence generation {t}"),
    }
}

/// What `plan` prints without `--json`.
fn summary(
    scenario: &Scenario,
    result: &RunResult,
    file: &PlanResult,
    backend: String,
    written: Option<String>,
) -> String {
    let s = &result.settings;
    // A budgeted search's population and iterations are each island's epoch's.
    let size = match &result.search {
        Some(st) => format!(
            "{} island{} of population {}, epochs of up to {} iterations",
            st.islands,
            if st.islands == 1 { "" } else { "s" },
            s.population,
            s.iterations
        ),
        None => format!("population {}, {} iterations", s.population, s.iterations),
    };
    let head = format!(
        "{} {} on {} ({size}, seed {}, {backend})\n",
        s.algorithm.name().to_uppercase(),
        s.scheme.name().to_uppercase(),
        scenario.name,
        s.seed,
    );
    // An energy objective's cost is in Wh (MODEL.md §21); a power model adds the energy.
    let energy = file
        .energy_wh
        .map_or(String::new(), |wh| format!(", {wh:.1} Wh"));
    let best = match (file.best_cost_s, file.travel_time_s) {
        (Some(c), _) if file.ensemble.is_some() => format!(
            "best {} of the members' arrival times: {c:.1} s ({}), feasible in every member\n",
            file.ensemble.as_ref().map_or("", |e| e.objective.as_str()),
            hms(c)
        ),
        (Some(_), Some(t)) if file.settings.objective.is_some() => {
            format!(
                "least energy: {energy_wh} (travel time {t:.1} s, {}), feasible\n",
                hms(t),
                energy_wh = file
                    .energy_wh
                    .map_or("?".into(), |wh| format!("{wh:.1} Wh"))
            )
        }
        (Some(c), _) => format!(
            "best travel time: {c:.1} s ({}){energy}, feasible\n",
            hms(c)
        ),
        (None, _) => format!(
            "no feasible path found (best candidate: {})\n",
            file.reason.map_or("unevaluated", |f| f.as_str())
        ),
    };
    let conv = format!(
        "evaluations: {} in {:.2} s wall; {}{}{}\n",
        result.evaluations,
        result.wall_s,
        convergence(result),
        if result.stopped_early {
            " (stopped early)"
        } else {
            ""
        },
        match &result.search {
            Some(st) if st.polished_candidates > 0 => format!(
                "; {} candidate{} polished at the end",
                st.polished_candidates,
                if st.polished_candidates == 1 { "" } else { "s" }
            ),
            _ => String::new(),
        }
    );
    let gap = match &file.gap {
        Some(g) => format!(
            "gap to {} ({:.1} s): {}\n",
            if g.reference == "levelset" {
                "the level set's T*, the least time"
            } else {
                "the graph baseline"
            },
            g.reference_time_s,
            g.describe()
        ),
        None => String::new(),
    };
    // The answer is the f64 CPU's: say so when another evaluator searched, or when the CPU
    // overruled the search's best.
    let confirmed = match &file.confirmation {
        Some(c) if !c.search_best_confirmed => format!(
            "the CPU (f64) refuted the search's best; the answer is the best of its {} ranked \
             candidates it confirmed\n",
            c.candidates
        ),
        Some(c) if !c.searched_on.starts_with("cpu") => {
            "the answer is confirmed by the CPU (f64)\n".to_string()
        }
        _ => String::new(),
    };
    let files = files_line(written);
    let spread = file.ensemble.as_ref().map_or(String::new(), ensemble_lines);
    head + &best + &spread + &conv + &gap + &confirmed + &files
}

/// An ensemble plan's arrival in its members (MODEL.md §20), and what its reference's route
/// on the mean current gives in them.
fn ensemble_lines(e: &asdplan::evaluation::ensemble::EnsembleRecord) -> String {
    let s = |t: Option<f64>| t.map_or("-".into(), |t| format!("{t:.1}"));
    let mut t = format!(
        "in its {} members: mean {} s, p10 {}, p50 {}, p90 {}, worst {} s",
        e.members,
        s(e.mean_s),
        s(e.p10_s),
        s(e.p50_s),
        s(e.p90_s),
        s(e.worst_s)
    );
    if let Some(share) = e.by_deadline {
        t += &format!("; {:.0} % of them by the deadline", 100.0 * share);
    }
    t += "\n";
    if let (Some(r), Some(c)) = (e.mean_current_route_s, e.objective_s()) {
        t += &format!(
            "the reference's route on the mean current: {r:.1} s in the members' {} (the plan \
             {:+.2} %)\n",
            e.objective,
            100.0 * (c - r) / r
        );
    }
    t
}

/// What was written, or that nothing was (without `--out` a plan is only printed).
fn files_line(written: Option<String>) -> String {
    match written {
        Some(w) => format!("wrote {w}\n"),
        None => "no files written: --out DIR writes result.json, path.csv and the figures\n".into(),
    }
}

/// Warns that `what` (the graph baseline, the level set: no search) ignores the search's
/// flags given.
fn warn_ignored(a: &PlanArgs, what: &str) {
    let (p, s) = (&a.run.planner, &a.search);
    let ignored: Vec<&str> = [
        ("--scheme", a.scheme.is_some()),
        ("--pop", p.pop.is_some()),
        ("--iters", p.iters.is_some()),
        ("--budget", s.budget.is_some()),
        ("--islands", s.islands.is_some()),
        ("--init", s.init.is_some()),
        ("--polish", s.polish.is_some()),
        ("--restarts", s.restarts.is_some()),
        ("--migrate-every", s.migrate_every.is_some()),
        ("--stop", a.run.stop.is_some()),
        ("--clearance", a.clearance.is_some()),
    ]
    .iter()
    .filter_map(|&(f, given)| given.then_some(f))
    .collect();
    if !ignored.is_empty() {
        eprintln!(
            "asdplan: warning: {what}; it ignores {}",
            ignored.join(", ")
        );
    }
}

/// What `--algo levelset` says of a 3-D scenario.
const LEVELSET_2D_ONLY: &str = "--algo levelset: 2-D only for now, and the scenario is 3-D \
                                (domain.depth_m, MODEL.md §19); its reference is --algo graph \
                                (the graph over depth layers)";

/// `plan --algo graph`: the baseline alone, with its three paths.
fn graph_plan(a: &PlanArgs) -> Result<()> {
    warn_ignored(a, "--algo graph is the deterministic baseline");
    let (scenario, b) = on_needed_frames(&a.scenario, |scenario| {
        one_current_for(scenario, &a.scenario, "--algo graph")?;
        let settings = a.refs.graph.checked(scenario)?;
        let mut spinner = Progress::new(a.run.quiet || a.json);
        spinner.stage("graph baseline (lattice search, refinement, spline fit)");
        let b = asdplan::planning::graph::baseline(scenario, &settings);
        spinner.finish();
        match b {
            Ok(b) => Ok(b),
            Err(e @ asdplan::planning::graph::GraphError::NoPath { .. }) => {
                Err(NoFeasiblePath(e.to_string()).into())
            }
            Err(e) => Err(anyhow!("--{e}")),
        }
    })?;
    let scenario = &scenario;
    let id = ScenarioId::of(scenario);
    let file = GraphResultFile::new(scenario, id, &b);
    let written = a
        .run
        .out
        .as_deref()
        .map(|dir| output::write_listed(dir, &report::graph_artifacts(scenario, &file, &b)))
        .transpose()?;
    let text = if a.json {
        json_text(&file)
    } else {
        graph_summary(scenario, &b, &file, written)
    };
    emit(None, &text)?;
    if file.best_cost_s.is_none() {
        return Err(NoFeasiblePath("the refined path is infeasible".into()).into());
    }
    Ok(())
}

fn graph_summary(
    scenario: &Scenario,
    b: &Baseline,
    file: &GraphResultFile,
    written: Option<String>,
) -> String {
    let time = |t: Option<f64>| t.map_or("infeasible".into(), |t| format!("{t:.1} s ({})", hms(t)));
    let mut t = format!(
        "GRAPH on {} (spacing {} cells, {} neighbours, {} legs, cpu)\n",
        scenario.name,
        b.spacing_cells,
        b.settings.neighbourhood.count(),
        b.legs
    );
    t += &format!(
        "lattice path:  {}  [{} nodes, {} edges, {} expanded, {:.2} s]\n",
        time(Some(b.lattice_time_s)),
        b.lattice.nodes,
        b.lattice.edges,
        b.lattice.expanded,
        b.lattice_s
    );
    if b.routes.len() > 1 {
        let r = &b.routes[b.route];
        t += &format!(
            "routes:        {} lattices refined coarsely; the {}-neighbour route was best\n",
            b.routes.len(),
            r.neighbours
        );
    }
    t += &format!(
        "refined path:  {}  [{} legs, {:.2} s]  <- best_cost_s\n",
        time(file.best_cost_s),
        b.legs,
        b.refine_s
    );
    let fam = b.spline_time_s();
    t += &format!(
        "spline family: {}{}  [m = {}, {:.2} s]\n",
        time(fam),
        fam.map_or(String::new(), |f| format!(
            ", {:+.3} % over the refined path",
            100.0 * (f - b.refined_time_s()) / b.refined_time_s()
        )),
        scenario.path.control_points,
        b.fit_s
    );
    t += &if b.obstacles_at_margin.is_empty() {
        "no obstacle constrains the refined path\n".to_string()
    } else {
        format!(
            "the refined path keeps the {}-cell margin from obstacle(s) {:?}\n",
            asdplan::planning::graph::refine::MARGIN_CELLS,
            b.obstacles_at_margin
        )
    };
    t += &files_line(written);
    t
}

/// What the evaluator says of the level set's path: its time tracked back and refined, and
/// whether a feasible path proves `T*` late.
fn confirmed_text(file: &report::LevelSetResultFile) -> String {
    let t_star = file.best_cost_s;
    let pct = |x: f64| 100.0 * (x - t_star) / t_star;
    match (&file.confirmed, &file.unconfirmed) {
        (Some(c), _) => {
            let mut t = format!(
                "the path timed by the evaluator: {:.1} s ({:+.3} %) as tracked back, {:.1} s \
                 ({:+.3} %) refined as the graph baseline's polyline [{:.2} s]\n",
                c.tracked_time_s,
                pct(c.tracked_time_s),
                c.refined_time_s,
                c.refined_gap_pct,
                c.wall_s
            );
            if c.refined_time_s < t_star {
                t += &format!(
                    "T* is late by at least {:.1} s: the refined path is feasible and faster \
                     (the error estimate counts it)\n",
                    t_star - c.refined_time_s
                );
            }
            t
        }
        (None, Some(why)) => format!("the path could not be confirmed by the evaluator: {why}\n"),
        (None, None) => String::new(),
    }
}

/// `plan --algo levelset`: `T*` with its error estimate and the optimal path (MODEL.md §18).
fn levelset_plan(a: &PlanArgs, started: Instant) -> Result<()> {
    warn_ignored(a, "--algo levelset solves for the least time itself");
    let settings = a.refs.levelset.settings(a.run.backend());
    // Every frame: a front is not bound by the planners' bound on the arrival.
    let scenario = super::settings::load(&a.scenario)?;
    if scenario.depth.is_some() {
        bail!("{LEVELSET_2D_ONLY}");
    }
    settings.validate(&scenario).map_err(|e| anyhow!("--{e}"))?;
    let mut spinner = Progress::new(a.run.quiet || a.json);
    spinner.stage(
        "level set (fronts from S until one reaches D, then at twice and four times the spacing)",
    );
    let exact = levelset::solve(&scenario, &settings);
    spinner.finish();
    let exact = match exact {
        Ok(x) => x,
        Err(e @ (LevelSetError::Unreached { .. } | LevelSetError::FrontLost { .. })) => {
            return Err(NoFeasiblePath(e.to_string()).into());
        }
        Err(LevelSetError::Setting(e)) => return Err(anyhow!("--{e}")),
        Err(e) => return Err(e.into()),
    };
    let file =
        report::LevelSetResultFile::new(&scenario, ScenarioId::of(&scenario), &settings, &exact);
    let written = a
        .run
        .out
        .as_deref()
        .map(|dir| output::write_listed(dir, &report::levelset_artifacts(&scenario, &file, &exact)))
        .transpose()?;
    let text = if a.json {
        json_text(&file)
    } else {
        let f = &exact.fine;
        let mut t = format!(
            "LEVELSET on {} (resolution {} cells, {} x {} nodes, {} steps of {:.1} s, {})\n",
            scenario.name,
            f.resolution_cells,
            f.lattice.nx,
            f.lattice.ny,
            f.steps,
            f.dt_s,
            f.backend
        );
        t += &format!(
            "least time T*: {:.1} s ({})  <- best_cost_s\n",
            f.time_s,
            hms(f.time_s)
        );
        if let (Some(c), Some(e)) = (exact.coarse_time_s, exact.error_estimate_s) {
            let coarsest = exact
                .coarsest_time_s
                .map_or(String::new(), |cc| format!(", at four times: {cc:.1} s"));
            let study = match exact
                .convergence
                .and_then(|c| c.observed_order.zip(c.extrapolated_s))
            {
                Some((p, x)) => format!("observed order {p:.2}, extrapolated {x:.1} s; "),
                None if exact.coarsest_time_s.is_some() => {
                    "no order observed (the differences do not shrink monotonically); ".into()
                }
                None => String::new(),
            };
            t += &format!(
                "at twice the spacing: {c:.1} s{coarsest}; {study}error estimate {e:.1} s ({:.3} %)\n",
                100.0 * e / f.time_s
            );
        }
        t += &format!(
            "optimal path: {} points tracked back from D\n",
            f.path.len()
        );
        t += &confirmed_text(&file);
        t += &files_line(written);
        t += &format!(
            "command: {:.2} s wall in all (the level set's {:.2} s, every resolution, and the files included)\n",
            started.elapsed().as_secs_f64(),
            exact.wall_s
        );
        t
    };
    emit(None, &text)
}
