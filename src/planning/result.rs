//! `result.json`'s records: what a planner run found, in the form it is written and read.

use serde::{Deserialize, Serialize};

use super::PlanDetail;
use crate::evaluation::Failure;
use crate::evaluation::cpu::PathTrace;
use crate::model::scenario::{Scenario, ScenarioId};
use crate::model::schemes::Scheme;
use crate::planning::graph::Reference;
use crate::planning::opt::{RunResult, SearchStats};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SettingsRecord {
    pub scenario: ScenarioId,
    pub backend: String,
    pub algorithm: String,
    pub scheme: String,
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
    /// What was minimised where it is not the time (`energy`, MODEL.md §21): `best_cost_s`
    /// and the history's costs are then its values (Wh), the time in `travel_time_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathPointRecord {
    pub x_m: f64,
    pub y_m: f64,
    pub t_s: Option<f64>,
    /// Depth, metres down, in a 3-D scenario (MODEL.md §19).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_m: Option<f64>,
    /// Where speed is a gene (MODEL.md §21), the through-water speed from this point on
    /// (the segment it starts; the last point, the last segment's), m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryRecord {
    pub iteration: usize,
    pub best_cost_s: Option<f64>,
    pub mean_feasible_cost_s: Option<f64>,
    pub feasible: usize,
    pub evaluations: u64,
    pub wall_s: f64,
}

/// What [`plan`](super::plan) found, as `result.json` holds it (serialised with serde, and
/// read back by `export`). `detail` holds what only the run that made it has (the optimizer's
/// own result, the baseline, the preset's choice); it is not serialised.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlanResult {
    pub settings: SettingsRecord,
    pub best_cost_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<Failure>,
    pub travel_time_s: Option<f64>,
    /// The energy spent over the travel time (MODEL.md §21), where the scenario has
    /// `[vehicle.power]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_wh: Option<f64>,
    pub best_genes: Vec<f64>,
    /// `[x, y]` cells, or `[x, y, z]` with z in metres in a 3-D scenario.
    pub control_points_cells: Vec<Vec<f64>>,
    pub path: Vec<PathPointRecord>,
    pub history: Vec<HistoryRecord>,
    /// The record of `history` at which the run converged (see
    /// `RunResult::convergence_generation`: a search's counts its generations, then its
    /// polish's steps), and the evaluations spent by then.
    pub convergence_generation: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence_evaluations: Option<u64>,
    pub stopped_early: bool,
    pub evaluations: u64,
    pub wall_s: f64,
    /// What a budgeted search did (islands, restarts, migration, polish); absent for the
    /// paper's single run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub search: Option<SearchStats>,
    /// The gap to the graph baseline, when it was computed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap: Option<GapRecord>,
    /// Which evaluator searched and how the f64 CPU evaluator confirmed the answer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confirmation: Option<Confirmation>,
    /// Where the plan starts before a time-varying forecast's first frame or arrives after
    /// its last, so that a frame's current was held (warned on stderr too).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forecast_coverage: Option<crate::model::field::grid::Coverage>,
    /// On an ensemble (MODEL.md §20): the path's arrival in every member and their
    /// statistics. `travel_time_s` and `best_cost_s` are then the objective's, and the
    /// path's point times the members' mean arrival at each point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ensemble: Option<crate::evaluation::ensemble::EnsembleRecord>,
    #[serde(skip)]
    pub detail: Option<Box<PlanDetail>>,
}

/// The answer is the f64 reference's: the search's ranked candidates re-timed on the CPU
/// (`planning::plan`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Confirmation {
    /// The evaluator that searched, as `settings.backend` names it.
    pub searched_on: String,
    /// The evaluator that judged the answer: the f64 CPU reference.
    pub confirmed_on: String,
    /// How many ranked candidates it re-timed (the search's best first).
    pub candidates: usize,
    /// Whether the search's own best was confirmed as the search judged it; when not, the
    /// answer is the next candidate the CPU found feasible (or, with none, the search's
    /// best with the CPU's verdict).
    pub search_best_confirmed: bool,
    /// The clearance (cells) the search kept outside every obstacle's disc.
    pub clearance_cells: f64,
}

pub(crate) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl PlanResult {
    /// The record of the run `r` on `scenario` (its best path traced as `trace`), without
    /// a gap or detail.
    pub fn new(
        scenario: &Scenario,
        id: ScenarioId,
        backend: String,
        r: &RunResult,
        trace: &PathTrace,
    ) -> PlanResult {
        let s = &r.settings;
        let cell = scenario.domain.cell_size_m;
        PlanResult {
            settings: SettingsRecord {
                scenario: id,
                backend,
                algorithm: s.algorithm.name().to_string(),
                scheme: s.scheme.name().to_string(),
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
                objective: None,
            },
            best_cost_s: finite(r.best.cost_s),
            feasible: r.best.feasible(),
            reason: r.best.failure,
            travel_time_s: r.best.travel_time_s,
            energy_wh: r.best.energy_wh,
            best_genes: r.best_genes.clone(),
            control_points_cells: r
                .best_points
                .chunks(scenario.dims())
                .map(<[f64]>::to_vec)
                .collect(),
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
            convergence_evaluations: r.convergence_record().map(|c| c.evaluations),
            stopped_early: r.stopped_early,
            evaluations: r.evaluations,
            wall_s: r.wall_s,
            search: r.search.clone(),
            gap: None,
            confirmation: None,
            forecast_coverage: None,
            ensemble: None,
            detail: None,
        }
    }
}

/// How a result compares with its reference (stored in `result.json` as `gap`): the graph
/// baseline's refined path, or the level set's `T*` (MODEL.md §18).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapRecord {
    /// `graph`, `graph3d` (the graph over depth layers, MODEL.md §19) or `levelset`.
    #[serde(default = "graph_name")]
    pub reference: String,
    /// The reference's time, s: the refined path's, or `T*`.
    #[serde(default)]
    pub reference_time_s: f64,
    /// The level set's error estimate, s: a gap below minus it (in percent of `T*`) would be
    /// a bug, not a result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_estimate_s: Option<f64>,
    /// The graph baseline's refined time, s (the graph reference only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refined_time_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spline_family_time_s: Option<f64>,
    /// Percent of the reference's time; `None` for an infeasible result.
    pub total_pct: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family_pct: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimizer_pct: Option<f64>,
}

fn graph_name() -> String {
    "graph".into()
}

impl GapRecord {
    pub fn new(baseline: &Reference, cost_s: f64) -> GapRecord {
        let gap = baseline.gap(cost_s);
        GapRecord {
            reference: if baseline.layered {
                "graph3d".into()
            } else {
                graph_name()
            },
            reference_time_s: baseline.refined_time_s,
            error_estimate_s: None,
            refined_time_s: Some(baseline.refined_time_s),
            spline_family_time_s: baseline.spline_family_time_s,
            total_pct: gap.map(|g| g.total_pct),
            family_pct: gap.and_then(|g| g.family_pct),
            optimizer_pct: gap.and_then(|g| g.optimizer_pct),
        }
    }

    /// The gap to the level set's `T*` (with its error estimate, s).
    pub fn levelset(optimum_s: f64, error_estimate_s: Option<f64>, cost_s: f64) -> GapRecord {
        GapRecord {
            reference: "levelset".into(),
            reference_time_s: optimum_s,
            error_estimate_s,
            refined_time_s: None,
            spline_family_time_s: None,
            total_pct: cost_s
                .is_finite()
                .then(|| 100.0 * (cost_s - optimum_s) / optimum_s),
            family_pct: None,
            optimizer_pct: None,
        }
    }

    /// Whether the gap lies below minus the reference's error: a path faster than the
    /// least time by more than its error, which is a defect of one or the other.
    pub fn below_the_optimum(&self) -> bool {
        match (self.total_pct, self.error_estimate_s) {
            (Some(t), Some(e)) => t < -100.0 * e / self.reference_time_s,
            _ => false,
        }
    }

    /// `+1.23 % (spline family +0.05 %, optimizer +1.18 %)`.
    pub fn describe(&self) -> String {
        match self.total_pct {
            None => "none (no feasible path)".into(),
            Some(t) => match (self.family_pct, self.optimizer_pct, self.error_estimate_s) {
                (Some(f), Some(o), _) => {
                    format!("{t:+.3} % (spline family {f:+.3} %, optimizer {o:+.3} %)")
                }
                (_, _, Some(e)) => format!(
                    "{t:+.3} % (T* known to +-{:.3} %, its estimated error)",
                    100.0 * e / self.reference_time_s
                ),
                _ => format!("{t:+.3} % (no feasible spline-family fit to split it)"),
            },
        }
    }
}

pub(crate) fn point_records(trace: &PathTrace, cell: f64) -> Vec<PathPointRecord> {
    trace
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| PathPointRecord {
            x_m: p[0] * cell,
            y_m: p[1] * cell,
            t_s: trace.times_s.as_ref().map(|t| t[i]),
            z_m: trace.depths_m.as_ref().map(|z| z[i]),
            speed_mps: (trace.speeds_mps.as_ref())
                .and_then(|v| v.get(i.min(v.len().saturating_sub(1))).copied()),
        })
        .collect()
}
