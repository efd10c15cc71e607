//! The files a planner run leaves behind: `result.json`, `path.csv`, and the figures
//! (through [`crate::plot`]). Built from a [`PlanResult`]; nothing here re-runs the model
//! except a trace of the best path for its points and times.

use std::path::Path;

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::cpu::{CpuEvaluator, PathTrace};
use crate::opt::{Algorithm, PlanResult};
use crate::output::{WriteError, write_atomic};
use crate::scenario::Scenario;
use crate::schemes::Scheme;

/// The scenario a result came from, identified by content.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioId {
    pub name: String,
    pub file: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
}

impl ScenarioId {
    pub fn of_file(scenario: &Scenario, path: &Path) -> ScenarioId {
        let bytes = std::fs::read(path).unwrap_or_default();
        ScenarioId {
            name: scenario.name.clone(),
            file: path.display().to_string(),
            sha256: Sha256::digest(&bytes)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct SettingsRecord {
    pub scenario: ScenarioId,
    pub backend: String,
    pub algorithm: &'static str,
    pub scheme: &'static str,
    pub per_annulus: Option<usize>,
    pub population: usize,
    pub iterations: usize,
    pub seed: u64,
    pub stop: bool,
    pub tol: f64,
    pub window: usize,
    pub elite_fraction: Option<f64>,
    pub crossover_fraction: Option<f64>,
    pub ratio: Option<f64>,
    pub mutation_rate: Option<f64>,
    pub selection: Option<&'static str>,
    pub beta_start: Option<f64>,
    pub beta_end: Option<f64>,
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
        let (ga, qp) = (s.algorithm == Algorithm::Ga, s.algorithm == Algorithm::Qpso);
        let cell = scenario.domain.cell_size_m;
        ResultFile {
            settings: SettingsRecord {
                scenario: id,
                backend,
                algorithm: s.algorithm.name(),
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
                elite_fraction: ga.then_some(s.ga.elite_fraction),
                crossover_fraction: ga.then_some(s.ga.crossover_fraction),
                ratio: ga.then_some(s.ga.ratio),
                mutation_rate: ga.then_some(s.ga.mutation_rate),
                selection: ga.then_some(s.ga.selection.name()),
                beta_start: qp.then_some(s.qpso.beta_start),
                beta_end: qp.then_some(s.qpso.beta_end),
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
            path: trace
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| PathPointRecord {
                    x_m: p[0] * cell,
                    y_m: p[1] * cell,
                    t_s: trace.times_s.as_ref().map(|t| t[i]),
                })
                .collect(),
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
        }
    }
}

/// `path.csv`: `x_m,y_m,t_s` for every path point (t_s empty where undefined).
pub fn path_csv(file: &ResultFile) -> String {
    let mut s = String::from("x_m,y_m,t_s\n");
    for p in &file.path {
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

/// Writes `result.json`, `path.csv`, `plan.svg` and `convergence.svg` into `dir`.
pub fn write_run(
    dir: &Path,
    scenario: &Scenario,
    file: &ResultFile,
    result: &PlanResult,
    trace: &PathTrace,
) -> Result<(), WriteError> {
    std::fs::create_dir_all(dir).map_err(|source| WriteError {
        path: dir.to_owned(),
        source,
    })?;
    let mut json = serde_json::to_string_pretty(file).expect("result serializes");
    json.push('\n');
    write_atomic(&dir.join("result.json"), json.as_bytes())?;
    write_atomic(&dir.join("path.csv"), path_csv(file).as_bytes())?;
    let paths = [crate::plot::PlotPath {
        label: format!(
            "{} ({})",
            result.settings.label(),
            file.best_cost_s.map_or("infeasible".into(), hms)
        ),
        trace: trace.clone(),
    }];
    let svg = crate::plot::plan_svg(scenario, &paths);
    write_atomic(&dir.join("plan.svg"), svg.as_bytes())?;
    let curves = [(paths[0].label.clone(), result.best_curve())];
    let svg = crate::plot::convergence_svg(&curves);
    write_atomic(&dir.join("convergence.svg"), svg.as_bytes())?;
    Ok(())
}

/// The trace of a result's best path, on the f64 reference evaluator.
pub fn trace_best(scenario: &Scenario, result: &PlanResult) -> PathTrace {
    CpuEvaluator::new(scenario).trace(&result.best_points)
}
