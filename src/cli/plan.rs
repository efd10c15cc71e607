//! `asdplan plan`: one planner run (GA or QPSO over a scheme), or the graph baseline alone.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use asdplan::Scenario;
use asdplan::graph::Baseline;
use asdplan::opt::{self, IterationRecord, PlanResult};
use asdplan::output::{self, json_text};
use asdplan::report::{self, GapRecord, GraphResultFile, ResultFile, ScenarioId, hms};

use super::args::{GraphArgs, RunArgs, SchemeArg, plan_algorithm_names};
use super::settings::{check_schemes, load};
use super::{baseline_or_warn, emit, make_evaluator, progress};

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// An optimizer of the registry (`ga`, `qpso`), or `graph` (the deterministic baseline
    /// every result is compared with).
    #[arg(long, default_value = "ga", value_parser = plan_algorithm_names())]
    pub algo: String,
    /// Control-point scheme (MODEL.md §7).
    #[arg(long, value_enum, default_value = "asd")]
    pub scheme: SchemeArg,
    #[command(flatten)]
    pub run: RunArgs,
    /// Print result.json instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Skip the graph baseline, and with it the optimality gap.
    #[arg(long)]
    pub no_gap: bool,
    #[command(flatten)]
    pub graph: GraphArgs,
}

pub fn run(a: PlanArgs) -> Result<()> {
    let scenario = load(&a.scenario)?;
    if a.algo == "graph" {
        return graph_plan(&a, &scenario);
    }
    let graph_settings = if a.no_gap {
        None
    } else {
        Some(a.graph.checked(&scenario)?)
    };
    let algorithm = a.run.planner.algorithm(&a.algo)?;
    let settings = a.run.settings(algorithm, a.scheme, false)?;
    check_schemes(&scenario, &a.scenario, &[settings.scheme])?;
    let mut ev = make_evaluator(a.run.backend(), &scenario)?;
    let bar = progress(settings.iterations as u64 + 1, a.run.quiet, "iterations");
    let mut observer = |r: &IterationRecord| {
        bar.set_position(r.iteration as u64 + 1);
        if r.best_cost_s.is_finite() {
            bar.set_message(format!("best {:.1} s", r.best_cost_s));
        }
        std::ops::ControlFlow::Continue(())
    };
    let result = opt::plan(&scenario, &settings, ev.as_mut(), &mut observer)?;
    bar.finish_and_clear();
    let trace = report::trace_best(&scenario, &result);
    let id = ScenarioId::of_file(&scenario, &a.scenario);
    let mut file = ResultFile::new(&scenario, id, ev.describe(), &result, &trace);
    let baseline = graph_settings
        .as_ref()
        .and_then(|g| baseline_or_warn(g, &scenario));
    if let Some((_, r)) = &baseline {
        file.gap = Some(GapRecord::new(r, result.best.cost_s));
    }
    let b = baseline.as_ref().map(|(b, _)| b);
    let written = match &a.run.out {
        Some(dir) => {
            let files = report::plan_artifacts(&scenario, &file, &result, &trace, b);
            output::write_all(dir, &files)?;
            Some(output::describe(dir, &files))
        }
        None => None,
    };
    let text = if a.json {
        json_text(&file)
    } else {
        summary(&scenario, &result, &file, ev.describe(), written)
    };
    emit(None, &text)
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
        "evaluations: {} in {:.2} s wall; convergence generation {}{}\n",
        result.evaluations,
        result.wall_s,
        result.convergence_generation,
        if result.stopped_early {
            " (stopped early)"
        } else {
            ""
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
    let b = asdplan::graph::baseline(scenario, &a.graph.checked(scenario)?)?;
    let id = ScenarioId::of_file(scenario, &a.scenario);
    let file = GraphResultFile::new(scenario, id, &b);
    let written = match &a.run.out {
        Some(dir) => {
            let files = report::graph_artifacts(scenario, &file, &b);
            output::write_all(dir, &files)?;
            Some(output::describe(dir, &files))
        }
        None => None,
    };
    if a.json {
        return emit(None, &json_text(&file));
    }
    emit(None, &graph_summary(scenario, &b, &file, written))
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
