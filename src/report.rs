//! The files a planner run leaves behind: `result.json`, `path.csv`, and the figures
//! (through [`crate::plot`]). Built from a [`PlanResult`]; nothing here re-runs the model
//! except a trace of the best path for its points and times.

use std::path::Path;

use serde::Serialize;

use crate::cpu::{CpuEvaluator, PathTrace};
use crate::evaluate::Evaluation;
use crate::graph::{Baseline, Reference, TimedPath};
use crate::opt::PlanResult;
use crate::output::Artifact;
use crate::scenario::Scenario;
use crate::schemes::Scheme;

/// The scenario a result came from, identified by content.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioId {
    pub name: String,
    pub file: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// The NetCDF file of its gridded current and that file's SHA-256 (MODEL.md §15).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_file: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid_sha256: Option<String>,
    /// What exports need to put a result on the globe (MODEL.md §15): the metres per
    /// cell, `[lon, lat]` of cell (0, 0) and the mission's start (UTC), where known.
    pub cell_size_m: f64,
    pub speed_mps: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin_lonlat: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_time: Option<String>,
}

impl ScenarioId {
    /// The id of a scenario read from `path` (its hash taken when it was read).
    pub fn of_file(scenario: &Scenario, path: &Path) -> ScenarioId {
        ScenarioId {
            name: scenario.name.clone(),
            file: path.display().to_string(),
            sha256: scenario.source_sha256.clone().unwrap_or_default(),
            grid_file: (scenario.current.grid.as_ref())
                .map(|g| g.origin.file.display().to_string()),
            grid_sha256: scenario.grid_sha256(),
            cell_size_m: scenario.domain.cell_size_m,
            speed_mps: scenario.speed_mps,
            origin_lonlat: scenario.origin_lonlat,
            start_time: scenario.start_epoch.map(crate::field::cftime::format),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct SettingsRecord {
    pub scenario: ScenarioId,
    pub backend: String,
    pub algorithm: String,
    pub scheme: &'static str,
    pub per_annulus: Option<usize>,
    pub population: usize,
    pub iterations: usize,
    pub seed: u64,
    pub stop: bool,
    pub tol: f64,
    pub window: usize,
    /// The optimizer's own parameters (`elite_fraction`, ... for GA; `beta_start`,
    /// `beta_end` for QPSO), from the registry.
    #[serde(flatten)]
    pub parameters: serde_json::Map<String, serde_json::Value>,
    pub control_points: usize,
    pub knots: usize,
    pub degree: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct PathPointRecord {
    pub x_m: f64,
    pub y_m: f64,
    pub t_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct HistoryRecord {
    pub iteration: usize,
    pub best_cost_s: Option<f64>,
    pub mean_feasible_cost_s: Option<f64>,
    pub feasible: usize,
    pub evaluations: u64,
    pub wall_s: f64,
}

/// `result.json`.
#[derive(Debug, Clone, Serialize)]
pub struct ResultFile {
    pub settings: SettingsRecord,
    pub best_cost_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<&'static str>,
    pub travel_time_s: Option<f64>,
    pub best_genes: Vec<f64>,
    pub control_points_cells: Vec<[f64; 2]>,
    pub path: Vec<PathPointRecord>,
    pub history: Vec<HistoryRecord>,
    pub convergence_generation: usize,
    pub stopped_early: bool,
    pub evaluations: u64,
    pub wall_s: f64,
    /// What a budgeted search did (islands, restarts, migration, polish); absent for the
    /// paper's single run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub search: Option<crate::opt::SearchStats>,
    /// The gap to the graph baseline, when it was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap: Option<GapRecord>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl ResultFile {
    pub fn new(
        scenario: &Scenario,
        id: ScenarioId,
        backend: String,
        r: &PlanResult,
        trace: &PathTrace,
    ) -> ResultFile {
        let s = &r.settings;
        let cell = scenario.domain.cell_size_m;
        ResultFile {
            settings: SettingsRecord {
                scenario: id,
                backend,
                algorithm: s.algorithm.name().to_string(),
                scheme: s.scheme.name(),
                per_annulus: match s.scheme {
                    Scheme::Asd { per_annulus } => Some(per_annulus),
                    _ => None,
                },
                population: s.population,
                iterations: s.iterations,
                seed: s.seed,
                stop: s.stop,
                tol: s.stop_rule.tol,
                window: s.stop_rule.window,
                parameters: s.algorithm.parameters(),
                control_points: scenario.path.control_points,
                knots: scenario.path.knots,
                degree: scenario.path.degree,
            },
            best_cost_s: finite(r.best.cost_s),
            feasible: r.best.feasible(),
            reason: r.best.failure.map(|f| f.as_str()),
            travel_time_s: r.best.travel_time_s,
            best_genes: r.best_genes.clone(),
            control_points_cells: r.best_points.chunks(2).map(|p| [p[0], p[1]]).collect(),
            path: point_records(trace, cell),
            history: r
                .history
                .iter()
                .map(|h| HistoryRecord {
                    iteration: h.iteration,
                    best_cost_s: finite(h.best_cost_s),
                    mean_feasible_cost_s: h.mean_feasible_cost_s,
                    feasible: h.feasible,
                    evaluations: h.evaluations,
                    wall_s: h.wall_s,
                })
                .collect(),
            convergence_generation: r.convergence_generation,
            stopped_early: r.stopped_early,
            evaluations: r.evaluations,
            wall_s: r.wall_s,
            search: r.search.clone(),
            gap: None,
        }
    }
}

/// `path.csv`: `x_m,y_m,t_s` for every path point (t_s empty where undefined).
pub fn path_csv(file: &ResultFile) -> String {
    points_csv(&file.path)
}

fn points_csv(points: &[PathPointRecord]) -> String {
    let mut s = String::from("x_m,y_m,t_s\n");
    for p in points {
        match p.t_s {
            Some(t) => s += &format!("{},{},{}\n", p.x_m, p.y_m, t),
            None => s += &format!("{},{},\n", p.x_m, p.y_m),
        }
    }
    s
}

/// `h:mm:ss` of a duration in seconds.
pub fn hms(seconds: f64) -> String {
    let s = seconds.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

/// The files of a `plan` run: `result.json`, `path.csv`, `plan.svg` (with the graph
/// baseline's refined path in grey when there is one) and `convergence.svg`.
pub fn plan_artifacts(
    scenario: &Scenario,
    file: &ResultFile,
    result: &PlanResult,
    trace: &PathTrace,
    baseline: Option<&Baseline>,
) -> Vec<Artifact> {
    let paths = [crate::plot::PlotPath {
        label: format!(
            "{} ({})",
            result.settings.label(),
            file.best_cost_s.map_or("infeasible".into(), hms)
        ),
        trace: trace.clone(),
    }];
    let reference = baseline.map(|b| crate::plot::PlotPath {
        label: format!("graph baseline, refined ({})", hms(b.refined_time_s())),
        trace: b.refined.trace.clone(),
    });
    let curves = [(paths[0].label.clone(), result.best_curve())];
    let files: Vec<Artifact> = vec![
        Artifact::json("result.json", file),
        Artifact::new("path.csv", path_csv(file)),
        Artifact::new(
            "plan.svg",
            crate::plot::plan_svg_with_reference(scenario, &paths, reference.as_ref()),
        ),
        Artifact::new(
            "convergence.svg",
            crate::plot::convergence_svg(
                &format!(
                    "{}: {}, best-so-far travel time",
                    scenario.name,
                    result.settings.label()
                ),
                &curves,
                baseline.map(|b| b.refined_time_s()),
            ),
        ),
    ]
    .into_iter()
    .chain(geojson_of(file))
    .collect();
    crate::plot::with_pngs(files)
}

/// `path.geojson` beside `path.csv` when the scenario has an origin and the path a time.
fn geojson_of(file: &impl Serialize) -> Option<Artifact> {
    let v = serde_json::to_value(file).ok()?;
    v["settings"]["scenario"].get("origin_lonlat")?;
    let w = crate::export::Waypoints::from_result(&v).ok()?;
    Some(Artifact::new("path.geojson", w.geojson().ok()?))
}

/// The trace of a result's best path, on the f64 reference evaluator.
pub fn trace_best(scenario: &Scenario, result: &PlanResult) -> PathTrace {
    CpuEvaluator::new(scenario).trace(&result.best_points)
}

/// How a result compares with the graph baseline (stored in `result.json` as `gap`).
#[derive(Debug, Clone, Serialize)]
pub struct GapRecord {
    pub refined_time_s: f64,
    pub spline_family_time_s: Option<f64>,
    /// Percent of the refined time; `None` for an infeasible result.
    pub total_pct: Option<f64>,
    pub family_pct: Option<f64>,
    pub optimizer_pct: Option<f64>,
}

impl GapRecord {
    pub fn new(baseline: &Reference, cost_s: f64) -> GapRecord {
        let gap = baseline.gap(cost_s);
        GapRecord {
            refined_time_s: baseline.refined_time_s,
            spline_family_time_s: baseline.spline_family_time_s,
            total_pct: gap.map(|g| g.total_pct),
            family_pct: gap.and_then(|g| g.family_pct),
            optimizer_pct: gap.and_then(|g| g.optimizer_pct),
        }
    }

    /// `+1.23 % (spline family +0.05 %, optimizer +1.18 %)`.
    pub fn describe(&self) -> String {
        match self.total_pct {
            None => "none (no feasible path)".into(),
            Some(t) => match (self.family_pct, self.optimizer_pct) {
                (Some(f), Some(o)) => {
                    format!("{t:+.3} % (spline family {f:+.3} %, optimizer {o:+.3} %)")
                }
                _ => format!("{t:+.3} % (no feasible spline-family fit to split it)"),
            },
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct GraphSettingsRecord {
    pub scenario: ScenarioId,
    pub algorithm: &'static str,
    pub spacing_cells: f64,
    pub neighbours: usize,
    pub legs: usize,
    pub iterations: usize,
    pub control_points: usize,
    pub knots: usize,
    pub degree: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct LatticeRecord {
    pub time_s: f64,
    pub nodes: usize,
    pub edges: usize,
    pub expanded: usize,
    pub points_cells: Vec<[f64; 2]>,
    pub times_s: Vec<f64>,
    pub wall_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TimedPathRecord {
    /// `None` where the path is infeasible.
    pub time_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<&'static str>,
    /// The family's free control points: waypoints of the polyline, or the spline's.
    pub control_points_cells: Vec<[f64; 2]>,
    pub knots: usize,
    pub degree: usize,
    pub path: Vec<PathPointRecord>,
    pub wall_s: f64,
}

/// `result.json` of `plan --algo graph`.
#[derive(Debug, Clone, Serialize)]
pub struct GraphResultFile {
    pub settings: GraphSettingsRecord,
    /// The refined time: the near-optimum over all paths.
    pub best_cost_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<&'static str>,
    pub travel_time_s: Option<f64>,
    pub lattice: LatticeRecord,
    /// The lattice routes (one per neighbourhood searched) taken through the coarse
    /// refinement levels, and the index of the one refined to the end.
    pub routes: Vec<crate::graph::Route>,
    pub route: usize,
    pub refined: TimedPathRecord,
    pub spline_family: TimedPathRecord,
    /// The clearance (cells) the refinement keeps from every obstacle disc.
    pub margin_cells: f64,
    /// Obstacles (indices in the scenario) the refined path passes at that margin: the
    /// optimum is pressed against them, so its time depends on the margin.
    pub obstacles_at_margin: Vec<usize>,
    pub wall_s: f64,
}

fn point_records(trace: &PathTrace, cell: f64) -> Vec<PathPointRecord> {
    trace
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| PathPointRecord {
            x_m: p[0] * cell,
            y_m: p[1] * cell,
            t_s: trace.times_s.as_ref().map(|t| t[i]),
        })
        .collect()
}

fn timed_record(
    p: &TimedPath,
    knots: usize,
    degree: usize,
    wall_s: f64,
    cell: f64,
) -> TimedPathRecord {
    let e = &p.trace.evaluation;
    TimedPathRecord {
        time_s: finite(e.cost_s),
        feasible: e.feasible(),
        reason: e.failure.map(|f| f.as_str()),
        control_points_cells: p.control_points.chunks(2).map(|c| [c[0], c[1]]).collect(),
        knots,
        degree,
        path: point_records(&p.trace, cell),
        wall_s,
    }
}

impl GraphResultFile {
    pub fn new(scenario: &Scenario, id: ScenarioId, b: &Baseline) -> GraphResultFile {
        let cell = scenario.domain.cell_size_m;
        let e = &b.refined.trace.evaluation;
        GraphResultFile {
            settings: GraphSettingsRecord {
                scenario: id,
                algorithm: "graph",
                spacing_cells: b.settings.spacing_cells,
                neighbours: b.settings.neighbourhood.count(),
                legs: b.settings.legs,
                iterations: b.settings.iterations,
                control_points: scenario.path.control_points,
                knots: scenario.path.knots,
                degree: scenario.path.degree,
            },
            best_cost_s: finite(e.cost_s),
            feasible: e.feasible(),
            reason: e.failure.map(|f| f.as_str()),
            travel_time_s: e.travel_time_s,
            lattice: LatticeRecord {
                time_s: b.lattice_time_s,
                nodes: b.lattice.nodes,
                edges: b.lattice.edges,
                expanded: b.lattice.expanded,
                points_cells: b.lattice.points.clone(),
                times_s: b.lattice.times_s.clone(),
                wall_s: b.lattice_s,
            },
            routes: b.routes.clone(),
            route: b.route,
            refined: timed_record(&b.refined, b.refined_knots, 1, b.refine_s, cell),
            spline_family: timed_record(
                &b.spline,
                scenario.path.knots,
                scenario.path.effective_degree(),
                b.fit_s,
                cell,
            ),
            margin_cells: crate::graph::refine::MARGIN_CELLS,
            obstacles_at_margin: b.obstacles_at_margin.clone(),
            wall_s: b.lattice_s + b.refine_s + b.fit_s,
        }
    }

    /// The refined path as `path.csv` rows.
    pub fn path_csv(&self) -> String {
        points_csv(&self.refined.path)
    }
}

/// The baseline's three paths for a figure: lattice, spline family, and the refined polyline
/// drawn on top.
pub fn baseline_plot_paths(b: &Baseline) -> Vec<crate::plot::PlotPath> {
    let lattice = PathTrace {
        points: b.lattice.points.clone(),
        times_s: Some(b.lattice.times_s.clone()),
        evaluation: Evaluation {
            cost_s: b.lattice_time_s,
            travel_time_s: Some(b.lattice_time_s),
            failure: None,
        },
    };
    let label = |name: &str, t: f64| {
        format!(
            "{name} ({})",
            if t.is_finite() {
                hms(t)
            } else {
                "infeasible".into()
            }
        )
    };
    vec![
        crate::plot::PlotPath {
            label: label("lattice", b.lattice_time_s),
            trace: lattice,
        },
        // The spline beneath the refined polyline it fits, so both stay visible.
        crate::plot::PlotPath {
            label: label("spline family", b.spline.cost_s()),
            trace: b.spline.trace.clone(),
        },
        crate::plot::PlotPath {
            label: label("refined", b.refined.cost_s()),
            trace: b.refined.trace.clone(),
        },
    ]
}

/// The files of `plan --algo graph`: `result.json`, `path.csv` (the refined path) and
/// `plan.svg` (all three paths).
pub fn graph_artifacts(scenario: &Scenario, file: &GraphResultFile, b: &Baseline) -> Vec<Artifact> {
    crate::plot::with_pngs(vec![
        Artifact::json("result.json", file),
        Artifact::new("path.csv", file.path_csv()),
        Artifact::new(
            "plan.svg",
            crate::plot::plan_svg(scenario, &baseline_plot_paths(b)),
        ),
    ])
}
