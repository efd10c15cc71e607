//! The paper's figure pairs (Figs. 2–7): every control-point scheme for each optimizer on
//! one scenario and seed, with the graph baseline as one more row and path. The runs of one
//! optimizer go through the evaluator in lockstep (one batch per generation).

use std::ops::ControlFlow;

use serde::Serialize;

use crate::evaluation::Evaluator;
use crate::evaluation::cpu::PathTrace;
use crate::model::scenario::Scenario;
use crate::model::scenario::ScenarioId;
use crate::model::schemes::Scheme;
use crate::output::Artifact;
use crate::output::hms;
use crate::output::plot::{Curve, PlotPath, convergence_svg, plan_svg, plan_svg_with_reference};
use crate::output::report::GraphResultFile;
use crate::planning::graph::{Baseline, Gap, Reference};
use crate::planning::levelset::Optimum;
use crate::planning::opt::{Algorithm, PlanError, PlanSettings, RunResult, plan_lockstep};

/// What a comparison found: per optimizer, one result per scheme (in the order given).
pub struct Comparison {
    pub groups: Vec<(Algorithm, Vec<(RunResult, PathTrace)>)>,
    pub baseline: Option<Baseline>,
    /// The level set's `T*` (MODEL.md §18), where the caller solved it: then the gap's
    /// reference.
    pub levelset: Option<Optimum>,
    pub backend: String,
    pub seed: u64,
    pub population: usize,
    pub iterations: usize,
}

/// Runs every scheme of `schemes` for every optimizer of `algorithms` on top of `base`.
pub fn compare(
    scenario: &Scenario,
    base: &PlanSettings,
    algorithms: &[Algorithm],
    schemes: &[Scheme],
    evaluator: &mut dyn Evaluator,
    baseline: Option<Baseline>,
) -> Result<Comparison, PlanError> {
    let mut groups = Vec::new();
    for algorithm in algorithms {
        let sets: Vec<PlanSettings> = schemes
            .iter()
            .map(|&scheme| PlanSettings {
                algorithm: algorithm.clone(),
                scheme,
                ..base.clone()
            })
            .collect();
        let results = plan_lockstep(scenario, &sets, evaluator, &mut |_, _| {
            ControlFlow::Continue(())
        })?;
        let traced = results
            .into_iter()
            .map(|r| {
                let t = crate::evaluation::cpu::CpuEvaluator::new(scenario).trace(&r.best_points);
                (r, t)
            })
            .collect();
        groups.push((algorithm.clone(), traced));
    }
    Ok(Comparison {
        groups,
        baseline,
        levelset: None,
        backend: evaluator.describe(),
        seed: base.seed,
        population: base.population,
        iterations: base.iterations,
    })
}

/// `compare.json`. Fields in alphabetical order, as the file has always had them.
#[derive(Debug, Clone, Serialize)]
pub struct CompareFile {
    pub backend: String,
    pub baseline: Option<Reference>,
    pub iterations: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub levelset: Option<Optimum>,
    pub population: usize,
    pub results: Vec<CompareRow>,
    pub scenario: String,
    pub seed: u64,
}

/// One planner's row of `compare.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    pub best_cost_s: Option<f64>,
    pub control_points_cells: Vec<Vec<f64>>,
    pub convergence_generation: usize,
    pub gap: Option<Gap>,
    /// Percent over the level set's `T*`, where it was solved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap_levelset_pct: Option<f64>,
    pub planner: String,
}

impl Comparison {
    pub fn reference(&self) -> Option<Reference> {
        self.baseline.as_ref().and_then(|b| b.reference())
    }

    pub fn file(&self, scenario: &Scenario) -> CompareFile {
        let reference = self.reference();
        let results = self
            .groups
            .iter()
            .flat_map(|(_, rs)| rs)
            .map(|(r, _)| CompareRow {
                best_cost_s: r.best.cost_s.is_finite().then_some(r.best.cost_s),
                control_points_cells: r
                    .best_points
                    .chunks(scenario.dims())
                    .map(<[f64]>::to_vec)
                    .collect(),
                convergence_generation: r.convergence_generation,
                gap: reference.and_then(|b| b.gap(r.best.cost_s)),
                gap_levelset_pct: self.levelset.and_then(|l| l.gap_pct(r.best.cost_s)),
                planner: r.settings.label(),
            })
            .collect();
        CompareFile {
            backend: self.backend.clone(),
            baseline: reference,
            iterations: self.iterations,
            levelset: self.levelset,
            population: self.population,
            results,
            scenario: scenario.name.clone(),
            seed: self.seed,
        }
    }

    /// The table the command prints: one row per planner, the baseline first (and the
    /// level set's `T*` before it, which is then the gap's reference).
    pub fn table(&self) -> String {
        if let Some(l) = self.levelset {
            return self.table_against(l);
        }
        let reference = self.reference();
        let gap_text = |c: Option<f64>| match (reference, c) {
            (Some(r), Some(c)) => r.gap(c).map_or("-".into(), |g| {
                format!(
                    "{:+.3} % ({})",
                    g.total_pct,
                    g.optimizer_pct
                        .map_or("-".into(), |o| format!("optimizer {o:+.3} %"))
                )
            }),
            _ => "-".into(),
        };
        let mut text = format!(
            "{:<10} {:>14} {:>10} {:>12}  {}\n",
            "planner", "best (s)", "h:mm:ss", "conv. gen.", "gap to the graph baseline"
        );
        if let Some(b) = &self.baseline {
            let t = b.refined_time_s();
            text += &format!(
                "{:<10} {:>14.1} {:>10} {:>12}  lattice {:.1} s, spline family {}\n",
                "GRAPH",
                t,
                hms(t),
                "-",
                b.lattice_time_s,
                b.spline_time_s().map_or("infeasible".into(), |f| format!(
                    "{f:.1} s ({:+.3} %)",
                    100.0 * (f - t) / t
                ))
            );
        }
        text += &self.planner_rows(gap_text);
        text
    }

    fn table_against(&self, l: Optimum) -> String {
        let gap = |c: Option<f64>| {
            c.and_then(|c| l.gap_pct(c))
                .map_or("-".into(), |g| format!("{g:+.3} %"))
        };
        let mut text = format!(
            "{:<10} {:>14} {:>10} {:>12}  {}\n",
            "planner", "best (s)", "h:mm:ss", "conv. gen.", "gap to the level set's T*"
        );
        text += &format!(
            "{:<10} {:>14.1} {:>10} {:>12}  the least time, +- {}\n",
            "LEVELSET",
            l.t_star_s,
            hms(l.t_star_s),
            "-",
            l.error_estimate_s.map_or("?".into(), |e| format!(
                "{e:.1} s ({:.3} %)",
                100.0 * e / l.t_star_s
            ))
        );
        if let Some(b) = &self.baseline {
            let t = b.refined_time_s();
            text += &format!(
                "{:<10} {:>14.1} {:>10} {:>12}  {}\n",
                "GRAPH",
                t,
                hms(t),
                "-",
                gap(Some(t))
            );
        }
        text += &self.planner_rows(gap);
        text
    }

    /// One row per planner run, its gap in the last column as `gap` words it (the graph
    /// baseline's table and the level set's differ only there).
    fn planner_rows(&self, gap: impl Fn(Option<f64>) -> String) -> String {
        let mut text = String::new();
        for (r, _) in self.groups.iter().flat_map(|(_, rs)| rs) {
            let cost = r.best.cost_s.is_finite().then_some(r.best.cost_s);
            text += &format!(
                "{:<10} {:>14} {:>10} {:>12}  {}\n",
                r.settings.label(),
                cost.map_or("infeasible".into(), |c| format!("{c:.1}")),
                cost.map_or("-".into(), hms),
                r.convergence_generation,
                gap(cost)
            );
        }
        text
    }

    /// `baseline.json` (with a baseline), then per optimizer `NAME-paths.svg`,
    /// `NAME-convergence.svg` and, when obstacles move or grow, one `NAME-SCHEME-timed.svg`
    /// per scheme; last `compare.json`.
    pub fn artifacts(&self, scenario: &Scenario, id: ScenarioId) -> Vec<Artifact> {
        let mut files = Vec::new();
        if let Some(b) = &self.baseline {
            files.push(Artifact::json(
                "baseline.json",
                &GraphResultFile::new(scenario, id, b),
            ));
        }
        let dynamic = scenario
            .obstacles
            .iter()
            .any(|o| o.growth_mps > 0.0 || o.velocity_mps != [0.0, 0.0]);
        for (algorithm, results) in &self.groups {
            let name = algorithm.name();
            let mut paths = Vec::new();
            let mut curves = Vec::new();
            let mut unit = crate::planning::opt::Progress::Iterations;
            for (r, trace) in results {
                let label = r.settings.label();
                if dynamic {
                    let one = [PlotPath {
                        label: label.clone(),
                        trace: trace.clone(),
                    }];
                    files.push(Artifact::new(
                        format!("{name}-{}-timed.svg", r.settings.scheme.name()),
                        plan_svg(scenario, &one),
                    ));
                }
                // Every path with its time, as the baseline has its own.
                let timed = match trace.evaluation.travel_time_s {
                    Some(t) if trace.evaluation.feasible() => format!("{label} ({})", hms(t)),
                    _ => format!("{label} (infeasible)"),
                };
                paths.push(PlotPath {
                    label: timed,
                    trace: trace.clone(),
                });
                let (u, curve) = Curve::of(label, r);
                unit = u;
                curves.push(curve);
            }
            // The baseline as on every map: the dashed grey reference.
            let reference = self.baseline.as_ref().map(|b| PlotPath {
                label: format!("graph baseline, refined ({})", hms(b.refined_time_s())),
                trace: b.refined.trace.clone(),
            });
            files.push(Artifact::new(
                format!("{name}-paths.svg"),
                plan_svg_with_reference(scenario, &paths, reference.as_ref()),
            ));
            files.push(Artifact::new(
                format!("{name}-convergence.svg"),
                convergence_svg(
                    &format!(
                        "{}: {}, best-so-far travel time",
                        scenario.name,
                        name.to_uppercase()
                    ),
                    unit,
                    &curves,
                    (self.baseline.as_ref())
                        .map(|b| ("graph baseline, refined", b.refined_time_s())),
                ),
            ));
        }
        files.push(Artifact::json("compare.json", &self.file(scenario)));
        crate::output::plot::with_pngs(files)
    }
}
