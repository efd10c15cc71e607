//! `asdplan plan`: one planner run (GA or QPSO over a scheme), or the graph baseline alone.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;

use asdplan::graph::{Baseline, Reference};
use asdplan::opt::{self, Algorithm, IterationRecord, PlanResult, PlanSettings, SearchSettings};
use asdplan::output::{self, json_text};
use asdplan::report::{self, GapRecord, GraphResultFile, ResultFile, ScenarioId, hms};
use asdplan::{Evaluator, Scenario};

use super::args::{
    GraphArgs, InitArg, Preset, RunArgs, SchemeArg, SearchArgs, plan_algorithm_names,
};
use super::settings::{PAPER_SIZE, check_schemes, load};

/// The `auto` preset's island size `(population, iterations per epoch)`: many small islands
/// that restart often find the best basin more reliably than a few large ones (measured on
/// the bundled scenarios at 100,000 evaluations; docs/PERFORMANCE.md).
const AUTO_SIZE: (usize, usize) = (50, 60);
use super::{NoFeasiblePath, baseline_or_warn, emit, make_evaluator, progress};

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// An optimizer of the registry (`ga`, `qpso`, `cmaes`), or `graph` (the deterministic baseline
    /// every result is compared with). Default: the preset's (`auto`: qpso; `paper`: ga).
    #[arg(long, value_parser = plan_algorithm_names())]
    pub algo: Option<String>,
    /// Control-point scheme (MODEL.md §7). Default: the preset's (`auto`: fs with the
    /// bearing bounds opened to a full turn; `paper`: asd).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeArg>,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub search: SearchArgs,
    /// Print result.json instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Skip the graph baseline: no gap, and no baseline seeds (the `auto` preset then
    /// starts from random populations). The same flag as `compare`'s and `montecarlo`'s;
    /// `--no-gap` is its old name.
    #[arg(long, visible_alias = "no-gap")]
    pub no_baseline: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
}

/// What `plan` runs: the paper's single run, or a budgeted search, on `scenario` (the
/// file's, or with the bearing bounds the preset opened).
pub(super) struct Choice {
    scenario: Scenario,
    settings: PlanSettings,
    search: Option<SearchSettings>,
    init: InitArg,
    /// What was chosen, in words, for the summary.
    described: String,
}

/// The `auto` preset's budget: about two seconds of a 2-core CPU's evaluations after the
/// baseline (whose ~3 s the seeds and the gap need anyway), from the work per path
/// (segments x (current and obstacle terms + ~8 for the spline point and the solve), about
/// 1e9 such terms a second on two cores), so it is the same on every machine; ten times
/// that on a GPU. Clamped to [4,000, 2,000,000]. A grid's bilinear lookup (two bisections,
/// eight loads) counts as 16 terms, 24 when it varies in time (the segments are then walked
/// one after another): measured, 30 ns a segment on the double-gyre scenario against ~1 ns
/// a vortex term.
fn auto_budget(scenario: &Scenario, gpu: bool) -> u64 {
    let grid = match &scenario.current.grid {
        None => 0,
        Some(g) if g.is_steady() => 16,
        Some(_) => 24,
    };
    let terms = scenario.path.segments() as f64
        * (scenario.current.vortices.len() + scenario.obstacles.len() + 8 + grid) as f64;
    let cpu = (2.0e9 / terms).round() as u64;
    let b = if gpu { cpu * 10 } else { cpu };
    b.clamp(4_000, 2_000_000)
}

/// The `auto` preset's islands for `budget` evaluations of epochs of `epoch` each: as many
/// as get two epochs each of the islands' four fifths (the polish has the rest), between
/// 1 and 8. An island needs more than one epoch (its restarts alternately refine and
/// explore): at the paper's 20,000, eight islands of 50 get under one epoch each, and on
/// paper-fixed GA-ASD came +4.8 % from the floor with eight, +0.5 % with two
/// (docs/PERFORMANCE.md).
fn auto_islands(budget: u64, epoch: u64) -> usize {
    let epochs = budget * 4 / 5 / (2 * epoch.max(1));
    epochs.clamp(1, 8) as usize
}

/// The `auto` preset's bearing bounds: those of the graph baseline's refined route as seen
/// from S, widened by 25 deg each way (a full turn at most); without a baseline, the goal's
/// bearing +/- 90 deg.
fn route_bearings(scenario: &Scenario, baseline: Option<&Baseline>) -> [f64; 2] {
    let centre = scenario.goal_bearing_deg();
    let Some(b) = baseline else {
        return [centre - 90.0, centre + 90.0];
    };
    let s = scenario.start;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for p in &b.refined.trace.points {
        let (dx, dy) = (p[0] - s[0], p[1] - s[1]);
        if dx.hypot(dy) < 1.0 {
            continue;
        }
        // The bearing relative to the goal's, in (-180, 180].
        let mut rel = dx.atan2(dy).to_degrees() - centre;
        rel -= (rel / 360.0).round() * 360.0;
        lo = lo.min(rel);
        hi = hi.max(rel);
    }
    let (lo, hi) = ((lo - 25.0).max(-180.0), (hi + 25.0).min(180.0));
    [centre + lo, centre + hi]
}

impl Choice {
    fn resolve(
        a: &PlanArgs,
        scenario: &Scenario,
        algo: &str,
        gpu: bool,
        baseline: Option<&Baseline>,
    ) -> Result<Choice> {
        let sa = &a.search;
        let auto = sa.preset == Preset::Auto;
        // The open scheme needs the baseline's route for its bearings; without it the
        // paper's annuli give random starts more structure.
        let scheme = a.scheme.unwrap_or(if auto && baseline.is_some() {
            SchemeArg::Open
        } else {
            SchemeArg::Asd
        });
        let mut scenario = scenario.clone();
        let mut described = String::new();
        if auto && a.scheme.is_none() && baseline.is_some() {
            scenario.path.theta_deg = route_bearings(&scenario, baseline);
        }
        // Every optimizer's flags are checked, whichever runs: a bad value is an error, not
        // something the choice of optimizer hides.
        a.run.algorithms(&Algorithm::builtin_names(), false)?;
        let algorithm = a.run.planner.algorithm(algo)?;
        let size = if auto { AUTO_SIZE } else { PAPER_SIZE };
        let settings = a.run.settings_sized(algorithm, scheme, false, size)?;
        check_schemes(&scenario, &a.scenario, &[settings.scheme])?;
        let any_search = sa.budget.is_some()
            || sa.islands.is_some()
            || sa.migrate_every.is_some()
            || sa.restarts.is_some()
            || sa.polish.is_some()
            || sa.init.is_some();
        let init = sa.init.unwrap_or(if auto && !a.no_baseline {
            InitArg::Baseline
        } else {
            InitArg::Random
        });
        if !auto && !any_search {
            return Ok(Choice {
                scenario,
                settings,
                search: None,
                init,
                described,
            });
        }
        let one_run = (settings.population * (settings.iterations + 1)) as u64;
        let budget = sa.budget.unwrap_or(if auto {
            auto_budget(&scenario, gpu)
        } else {
            one_run
        });
        let search = SearchSettings {
            budget,
            islands: sa.islands.unwrap_or(if auto {
                auto_islands(budget, one_run)
            } else {
                1
            }),
            // Migration pulls every island into one basin: on the bundled scenarios QPSO-ASD
            // found the best basin on 3 of 3 seeds without it, 1 of 3 with it every 10
            // generations (docs/PERFORMANCE.md), so it is there to be asked for.
            migrate_every: sa.migrate_every.unwrap_or(0),
            // A budget larger than one run is spent on restarts unless asked otherwise.
            restarts: sa
                .restarts
                .unwrap_or(auto || sa.budget.is_some_and(|b| b > one_run)),
            polish: sa.polish.unwrap_or(auto),
            polish_share: 0.2,
            polish_candidates: 8,
            // A third of an island's epoch.
            epoch_polish: (settings.population * (settings.iterations + 1) / 3) as u64,
            seeds: Vec::new(),
            base: settings.clone(),
        };
        search.validate().map_err(|e| anyhow::anyhow!("--{e}"))?;
        if auto {
            described = format!(
                "preset auto chose {}, {} of {}, budget {} evaluations ({}), init {}, \
                 {}, restarts {}, polish {}{}\n",
                settings.label(),
                match search.islands {
                    1 => "1 island".to_string(),
                    k => format!("{k} islands"),
                },
                settings.population,
                search.budget,
                if sa.budget.is_some() {
                    "as asked"
                } else if gpu {
                    "sized for a hardware GPU"
                } else {
                    "sized for two CPU cores"
                },
                if init == InitArg::Baseline {
                    "baseline"
                } else {
                    "random"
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
                if a.scheme.is_none() && baseline.is_some() {
                    format!(
                        ", bearings {:.0}..{:.0} deg",
                        scenario.path.theta_deg[0], scenario.path.theta_deg[1]
                    )
                } else {
                    String::new()
                }
            );
        }
        Ok(Choice {
            scenario,
            settings,
            search: Some(search),
            init,
            described,
        })
    }
}

/// One planner run as `plan` makes it: the preset's choice and the baseline it used.
pub(super) struct Solved {
    pub choice: Choice,
    pub result: PlanResult,
    pub baseline: Option<(Baseline, Reference)>,
}

/// Plans on `scenario` with `plan`'s flags `a` (the preset's choice, the graph baseline for
/// seeds and the gap), with `warm` (control points, cells) among the first guesses: a
/// mission's re-plan starts from the rest of its previous plan. `a.algo` is not `graph`.
pub(super) fn solve(
    a: &PlanArgs,
    scenario: &Scenario,
    ev: &mut dyn Evaluator,
    warm: Vec<Vec<f64>>,
    quiet: bool,
) -> Result<Solved> {
    let auto = a.search.preset == Preset::Auto;
    let algo = a
        .algo
        .clone()
        .unwrap_or_else(|| if auto { "qpso" } else { "ga" }.to_string());
    if a.no_baseline && a.search.init == Some(InitArg::Baseline) {
        bail!("--init baseline: needs the graph baseline, which --no-baseline skips");
    }
    let want_baseline = !a.no_baseline;
    let graph_settings = want_baseline
        .then(|| a.graph.checked(scenario))
        .transpose()?;
    let baseline = graph_settings
        .as_ref()
        .and_then(|g| baseline_or_warn(g, scenario));
    // A software adapter (lavapipe) is slower than the CPU evaluator: only a hardware GPU
    // earns the larger budget.
    let gpu = ev.hardware_gpu();
    let mut choice = Choice::resolve(a, scenario, &algo, gpu, baseline.as_ref().map(|b| &b.0))?;
    if let Some(search) = &mut choice.search {
        if let Some((b, _)) = &baseline
            && choice.init == InitArg::Baseline
        {
            search.seeds = vec![b.spline.control_points.clone()];
        }
        search.seeds.extend(warm);
    }
    let settings = &choice.settings;
    let steps = match &choice.search {
        Some(s) => s.budget,
        None => settings.iterations as u64 + 1,
    };
    let what = if choice.search.is_some() {
        "evaluations"
    } else {
        "iterations"
    };
    let bar = progress(steps, quiet, what);
    let searching = choice.search.is_some();
    let mut observer = |r: &IterationRecord| {
        bar.set_position(if searching {
            r.evaluations
        } else {
            r.iteration as u64 + 1
        });
        if r.best_cost_s.is_finite() {
            bar.set_message(format!("best {:.1} s", r.best_cost_s));
        }
        std::ops::ControlFlow::Continue(())
    };
    let result = match &choice.search {
        None => opt::plan(&choice.scenario, settings, ev, &mut observer)?,
        Some(s) => opt::search(&choice.scenario, s, ev, &mut observer)?,
    };
    bar.finish_and_clear();
    Ok(Solved {
        choice,
        result,
        baseline,
    })
}

pub fn run(a: PlanArgs) -> Result<()> {
    let started = Instant::now();
    let scenario = load(&a.scenario)?;
    if a.algo.as_deref() == Some("graph") {
        return graph_plan(&a, &scenario);
    }
    let mut ev = make_evaluator(a.run.backend(), &scenario)?;
    let Solved {
        choice,
        result,
        baseline,
    } = solve(&a, &scenario, ev.as_mut(), Vec::new(), a.run.quiet)?;
    let trace = report::trace_best(&scenario, &result);
    let id = ScenarioId::of_file(&scenario, &a.scenario);
    let mut file = ResultFile::new(&choice.scenario, id, ev.describe(), &result, &trace);

    if let Some((_, r)) = &baseline {
        file.gap = Some(GapRecord::new(r, result.best.cost_s));
    }
    let b = baseline.as_ref().map(|(b, _)| b);
    let written = a
        .run
        .out
        .as_deref()
        .map(|dir| {
            let files = report::plan_artifacts(&scenario, &file, &result, &trace, b);
            output::write_listed(dir, &files)
        })
        .transpose()?;
    let text = if a.json {
        json_text(&file)
    } else {
        let mut t = choice.described.clone();
        t += &summary(&scenario, &result, &file, ev.describe(), written);
        t += &format!(
            "command: {:.2} s wall in all (the planner's {:.2} s, the graph baseline and the files included)\n",
            started.elapsed().as_secs_f64(),
            result.wall_s
        );
        t
    };
    emit(None, &text)?;
    if !result.best.feasible() {
        return Err(NoFeasiblePath(format!(
            "the best candidate fails by {}",
            result.best.failure.map_or("unevaluated", |f| f.as_str())
        ))
        .into());
    }
    Ok(())
}

/// What `plan` prints without `--json`.
fn summary(
    scenario: &Scenario,
    result: &PlanResult,
    file: &ResultFile,
    backend: String,
    written: Option<String>,
) -> String {
    let s = &result.settings;
    let head = format!(
        "{} {} on {} (population {}, {} iterations, seed {}, {backend})\n",
        s.algorithm.name().to_uppercase(),
        s.scheme.name().to_uppercase(),
        scenario.name,
        s.population,
        s.iterations,
        s.seed,
    );
    let best = match file.best_cost_s {
        Some(c) => format!("best travel time: {c:.1} s ({}), feasible\n", hms(c)),
        None => format!(
            "no feasible path found (best candidate: {})\n",
            file.reason.unwrap_or("unevaluated")
        ),
    };
    let conv = format!(
        "evaluations: {} in {:.2} s wall; convergence generation {}{}{}\n",
        result.evaluations,
        result.wall_s,
        result.convergence_generation,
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
            "gap to the graph baseline ({:.1} s): {}\n",
            g.refined_time_s,
            g.describe()
        ),
        None => String::new(),
    };
    let files = written.map_or(String::new(), |w| format!("wrote {w}\n"));
    head + &best + &conv + &gap + &files
}

/// `plan --algo graph`: the baseline alone, with its three paths.
fn graph_plan(a: &PlanArgs, scenario: &Scenario) -> Result<()> {
    let p = &a.run.planner;
    let s = &a.search;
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
    ]
    .into_iter()
    .filter_map(|(f, given)| given.then_some(f))
    .collect();
    if !ignored.is_empty() {
        eprintln!(
            "asdplan: warning: --algo graph is the deterministic baseline; it ignores {}",
            ignored.join(", ")
        );
    }
    let b = match asdplan::graph::baseline(scenario, &a.graph.checked(scenario)?) {
        Ok(b) => b,
        Err(e @ asdplan::graph::GraphError::NoPath { .. }) => {
            return Err(NoFeasiblePath(e.to_string()).into());
        }
        Err(e) => return Err(e.into()),
    };
    let id = ScenarioId::of_file(scenario, &a.scenario);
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
        b.settings.spacing_cells,
        b.settings.neighbourhood.count(),
        b.settings.legs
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
        b.settings.legs,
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
            asdplan::graph::refine::MARGIN_CELLS,
            b.obstacles_at_margin
        )
    };
    if let Some(w) = written {
        t += &format!("wrote {w}\n");
    }
    t
}
