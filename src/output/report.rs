//! The files a planner run leaves behind: `result.json` (the [`PlanResult`] itself),
//! `path.csv`, and the figures (through [`crate::output::plot`]); and the graph baseline's
//! `result.json`. Nothing here re-runs the model.

use serde::Serialize;

use crate::evaluation::Evaluation;
use crate::evaluation::cpu::PathTrace;
use crate::model::scenario::{Scenario, ScenarioId};
use crate::output::{Artifact, hms};
use crate::planning::graph::{Baseline, TimedPath};
use crate::planning::result::{PathPointRecord, finite, point_records};
use crate::planning::{PlanDetail, PlanResult};

/// `path.csv`: `x_m,y_m,t_s` for every path point (t_s empty where undefined).
pub fn path_csv(file: &PlanResult) -> String {
    points_csv(&file.path)
}

/// `x_m,y_m,t_s` per point, `z_m` after them for a 3-D path (MODEL.md §19), and `speed_mps`
/// last where speed is a gene (MODEL.md §21).
fn points_csv(points: &[PathPointRecord]) -> String {
    let three_d = points.first().is_some_and(|p| p.z_m.is_some());
    let speeds = points.first().is_some_and(|p| p.speed_mps.is_some());
    let mut s = String::from("x_m,y_m,t_s");
    s += if three_d { ",z_m" } else { "" };
    s += if speeds { ",speed_mps\n" } else { "\n" };
    for p in points {
        let t = p.t_s.map_or(String::new(), |t| t.to_string());
        s += &format!("{},{},{t}", p.x_m, p.y_m);
        if let Some(z) = p.z_m {
            s += &format!(",{z}");
        }
        if let Some(v) = p.speed_mps {
            s += &format!(",{v}");
        }
        s.push('\n');
    }
    s
}

/// A plan's convergence figure: the best-so-far travel time against its reference, or the
/// best-so-far energy (Wh, no reference) for `--objective energy`.
fn convergence(
    scenario: &Scenario,
    file: &PlanResult,
    result: &crate::planning::opt::RunResult,
    unit: crate::planning::opt::Progress,
    curve: crate::output::plot::Curve,
    exact: Option<&crate::planning::levelset::Exact>,
    baseline: Option<&Baseline>,
) -> String {
    let label = result.settings.label();
    if file.settings.objective.is_some() {
        let title = format!("{}: {label}, best-so-far energy", scenario.name);
        return crate::output::plot::convergence_svg_of(
            &title,
            unit,
            &[curve],
            None,
            "energy (Wh)",
        );
    }
    crate::output::plot::convergence_svg(
        &format!("{}: {label}, best-so-far travel time", scenario.name),
        unit,
        &[curve],
        exact
            .map(|x| ("the level set's T*, the least time", x.fine.time_s))
            .or(baseline.map(|b| ("graph baseline, refined", b.refined_time_s()))),
    )
}

/// The files of a `plan` run: `result.json`, `path.csv`, `plan.svg` (with the graph
/// baseline's refined path in grey when there is one), `convergence.svg`, and for a 3-D
/// scenario `depth.svg` (the depth section).
pub fn plan_artifacts(
    scenario: &Scenario,
    file: &PlanResult,
    detail: &PlanDetail,
    exact: Option<&crate::planning::levelset::Exact>,
) -> Vec<Artifact> {
    let (result, trace) = (&detail.run, &detail.trace);
    let baseline = detail.baseline.as_ref();
    let paths = [crate::output::plot::PlotPath {
        label: format!(
            "{} ({})",
            result.settings.label(),
            match (file.best_cost_s.and(file.travel_time_s), file.energy_wh) {
                (Some(t), Some(wh)) => format!("{}, {wh:.1} Wh", hms(t)),
                (Some(t), None) => hms(t),
                (None, _) => "infeasible".into(),
            }
        ),
        trace: trace.clone(),
    }];
    // The gap's reference in grey: the level set's optimal path where it ran, else the graph
    // baseline's refined path.
    let reference = match exact {
        Some(x) => Some(levelset_plot_path(&x.fine)),
        None => baseline.map(|b| crate::output::plot::PlotPath {
            label: format!("graph baseline, refined ({})", hms(b.refined_time_s())),
            trace: b.refined.trace.clone(),
        }),
    };
    let (unit, curve) = crate::output::plot::Curve::of(paths[0].label.clone(), result);
    let files: Vec<Artifact> = vec![
        Artifact::json("result.json", file),
        Artifact::new("path.csv", path_csv(file)),
        Artifact::new(
            "plan.svg",
            crate::output::plot::plan_svg_with_reference(scenario, &paths, reference.as_ref()),
        ),
        Artifact::new(
            "convergence.svg",
            convergence(scenario, file, result, unit, curve, exact, baseline),
        ),
    ]
    .into_iter()
    .chain(geojson_of(file))
    .chain(file.ensemble.as_ref().map(|e| {
        let svg =
            crate::output::spread::arrivals_svg(&scenario.name, e, scenario.endurance.deadline_s);
        Artifact::new("arrivals.svg", svg)
    }))
    .chain(scenario.depth.is_some().then(|| {
        Artifact::new(
            "depth.svg",
            crate::output::plot::depth_section_svg(scenario, trace, &paths[0].label),
        )
    }))
    .collect();
    crate::output::plot::with_pngs(files)
}

/// `path.geojson` beside `path.csv` when the scenario has an origin and the path a time.
fn geojson_of(file: &PlanResult) -> Option<Artifact> {
    let id = &file.settings.scenario;
    if id.origin_lonlat.is_none() && id.proj.is_none() {
        return None;
    }
    let w = crate::output::export::Waypoints::from_plan(file).ok()?;
    Some(Artifact::new("path.geojson", w.geojson().ok()?))
}

#[derive(Debug, Clone, Serialize)]
pub struct GraphSettingsRecord {
    pub scenario: ScenarioId,
    pub algorithm: &'static str,
    pub spacing_cells: f64,
    /// A 3-D lattice's depth layers, metres.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layers_m: Option<Vec<f64>>,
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
    /// Each point's depth, metres, in 3-D.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depths_m: Option<Vec<f64>>,
    pub times_s: Vec<f64>,
    pub wall_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TimedPathRecord {
    /// `None` where the path is infeasible.
    pub time_s: Option<f64>,
    pub feasible: bool,
    pub reason: Option<&'static str>,
    /// The family's free control points: waypoints of the polyline, or the spline's
    /// (`[x, y, z]` in 3-D, depth in metres).
    pub control_points_cells: Vec<Vec<f64>>,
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
    pub routes: Vec<crate::planning::graph::Route>,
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
        control_points_cells: (p.control_points)
            .chunks(if p.trace.depths_m.is_some() { 3 } else { 2 })
            .map(|c| c.to_vec())
            .collect(),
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
                spacing_cells: b.spacing_cells,
                layers_m: b.layers_m.clone(),
                neighbours: b.settings.neighbourhood.count(),
                legs: b.legs,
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
                depths_m: b.lattice.depths_m.clone(),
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
            margin_cells: crate::planning::graph::refine::MARGIN_CELLS,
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
pub fn baseline_plot_paths(b: &Baseline) -> Vec<crate::output::plot::PlotPath> {
    let lattice = PathTrace {
        points: b.lattice.points.clone(),
        depths_m: b.lattice.depths_m.clone(),
        times_s: Some(b.lattice.times_s.clone()),
        speeds_mps: None,
        evaluation: Evaluation {
            cost_s: b.lattice_time_s,
            travel_time_s: Some(b.lattice_time_s),
            failure: None,
            energy_wh: None,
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
        crate::output::plot::PlotPath {
            label: label("lattice", b.lattice_time_s),
            trace: lattice,
        },
        // The spline beneath the refined polyline it fits, so both stay visible.
        crate::output::plot::PlotPath {
            label: label("spline family", b.spline.cost_s()),
            trace: b.spline.trace.clone(),
        },
        crate::output::plot::PlotPath {
            label: label("refined", b.refined.cost_s()),
            trace: b.refined.trace.clone(),
        },
    ]
}

/// The files of `plan --algo graph`: `result.json`, `path.csv` (the refined path) and
/// `plan.svg` (all three paths).
pub fn graph_artifacts(scenario: &Scenario, file: &GraphResultFile, b: &Baseline) -> Vec<Artifact> {
    crate::output::plot::with_pngs(vec![
        Artifact::json("result.json", file),
        Artifact::new("path.csv", file.path_csv()),
        Artifact::new(
            "plan.svg",
            crate::output::plot::plan_svg(scenario, &baseline_plot_paths(b)),
        ),
    ])
}

/// `result.json` of `plan --algo levelset`: `T*` (MODEL.md §18) with its error estimate
/// and the optimal path, as the other planners' files have them.
#[derive(Debug, Clone, Serialize)]
pub struct LevelSetResultFile {
    pub settings: LevelSetSettingsRecord,
    /// `T*`, s.
    pub best_cost_s: f64,
    pub feasible: bool,
    /// The convergence study's bound on `|T* - T(h)|`, s (`planning::levelset::Convergence`);
    /// `None` when the coarser resolutions were not solved.
    pub error_estimate_s: Option<f64>,
    /// `T*` at twice the spacing, s.
    pub coarse_time_s: Option<f64>,
    /// `T*` at four times the spacing, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coarsest_time_s: Option<f64>,
    /// The order of convergence the three resolutions show, where they converge monotonically.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub observed_order: Option<f64>,
    /// Richardson's extrapolation of `T*` from them, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extrapolated_s: Option<f64>,
    /// The node spacing, cells.
    pub resolution: f64,
    /// The optimal path tracked back from D, S first.
    pub path: Vec<PathPointRecord>,
    /// That path timed by the reference evaluator and refined (`planning::levelset::
    /// Exact::confirmed`); absent where not asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub confirmed: Option<ConfirmedRecord>,
    /// Why no path could be confirmed, where one was asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unconfirmed: Option<String>,
    pub steps: usize,
    pub dt_s: f64,
    pub wall_s: f64,
}

/// The level set's path as the evaluator every planner is timed by sees it.
#[derive(Debug, Clone, Serialize)]
pub struct ConfirmedRecord {
    /// The path tracked back, as a polyline of the graph baseline's finest legs, timed.
    pub tracked_time_s: f64,
    /// That polyline refined as the baseline refines its own: a feasible path, so an upper
    /// bound on the least time.
    pub refined_time_s: f64,
    /// The scenario's spline family fitted to it and polished, `None` when infeasible.
    pub spline_time_s: Option<f64>,
    /// `(refined - T*) / T*`, percent.
    pub refined_gap_pct: f64,
    pub wall_s: f64,
}

impl ConfirmedRecord {
    pub fn new(c: &crate::planning::graph::Confirmed, t_star_s: f64) -> ConfirmedRecord {
        let s = c.spline.cost_s();
        ConfirmedRecord {
            tracked_time_s: c.tracked.cost_s(),
            refined_time_s: c.refined.cost_s(),
            spline_time_s: s.is_finite().then_some(s),
            refined_gap_pct: 100.0 * (c.refined.cost_s() - t_star_s) / t_star_s,
            wall_s: c.wall_s,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct LevelSetSettingsRecord {
    pub scenario: ScenarioId,
    pub algorithm: &'static str,
    pub backend: String,
    pub resolution_cells: f64,
    /// The lattice's own spacing (the domain in whole intervals), cells.
    pub spacing_cells: [f64; 2],
    /// Nodes along x and y, the three beyond the domain on every side included.
    pub nodes: [usize; 2],
    pub cfl: f64,
    pub max_time_s: f64,
}

impl LevelSetResultFile {
    pub fn new(
        scenario: &Scenario,
        id: ScenarioId,
        settings: &crate::planning::levelset::LevelSetSettings,
        exact: &crate::planning::levelset::Exact,
    ) -> LevelSetResultFile {
        let f = &exact.fine;
        let cell = scenario.domain.cell_size_m;
        LevelSetResultFile {
            settings: LevelSetSettingsRecord {
                scenario: id,
                algorithm: "levelset",
                backend: f.backend.clone(),
                resolution_cells: f.resolution_cells,
                spacing_cells: f.lattice.h,
                nodes: [f.lattice.nx, f.lattice.ny],
                cfl: settings.cfl,
                max_time_s: settings.time_limit(scenario),
            },
            best_cost_s: f.time_s,
            feasible: true,
            error_estimate_s: exact.error_estimate_s,
            coarse_time_s: exact.coarse_time_s,
            coarsest_time_s: exact.coarsest_time_s,
            observed_order: exact.convergence.and_then(|c| c.observed_order),
            extrapolated_s: exact.convergence.and_then(|c| c.extrapolated_s),
            resolution: f.resolution_cells,
            path: f
                .path
                .iter()
                .map(|p| PathPointRecord {
                    z_m: None,
                    x_m: p[0] * cell,
                    y_m: p[1] * cell,
                    t_s: Some(p[2]),
                    speed_mps: None,
                })
                .collect(),
            confirmed: (exact.confirmed.as_ref()).map(|c| ConfirmedRecord::new(c, f.time_s)),
            unconfirmed: exact.unconfirmed.clone(),
            steps: f.steps,
            dt_s: f.dt_s,
            wall_s: exact.wall_s,
        }
    }
}

/// The optimal path as a figure's path: its points and times, its evaluation `T*`.
pub fn levelset_plot_path(
    front: &crate::planning::levelset::Front,
) -> crate::output::plot::PlotPath {
    crate::output::plot::PlotPath {
        label: format!("time-optimal path, level set ({})", hms(front.time_s)),
        trace: PathTrace {
            points: front.path.iter().map(|p| [p[0], p[1]]).collect(),
            depths_m: None,
            times_s: Some(front.path.iter().map(|p| p[2]).collect()),
            speeds_mps: None,
            evaluation: Evaluation {
                cost_s: front.time_s,
                travel_time_s: Some(front.time_s),
                failure: None,
                energy_wh: None,
            },
        },
    }
}

/// The fronts a figure draws: eight times evenly to `T*`.
pub fn levelset_fronts(front: &crate::planning::levelset::Front) -> crate::output::plot::Fronts {
    let levels: Vec<f64> = (1..=8).map(|k| front.time_s * k as f64 / 8.0).collect();
    crate::output::plot::Fronts {
        horizon_s: front.time_s,
        lines: front.contours(&levels),
    }
}

/// The files of `plan --algo levelset`: `result.json`, `path.csv` (the optimal path),
/// `arrival.csv` (when each node inside the domain was first reached) and `plan.svg` (the
/// fronts at eight times over the field, with the path).
pub fn levelset_artifacts(
    scenario: &Scenario,
    file: &LevelSetResultFile,
    exact: &crate::planning::levelset::Exact,
) -> Vec<Artifact> {
    let f = &exact.fine;
    let cell = scenario.domain.cell_size_m;
    let mut arrival = String::from("x_m,y_m,t_s\n");
    let l = f.lattice;
    for j in 0..l.ny {
        for i in 0..l.nx {
            let p = l.position(i, j);
            if !scenario.domain.contains(p) {
                continue;
            }
            let t = f.arrival_s[j * l.nx + i];
            if t.is_nan() {
                arrival += &format!("{},{},\n", p[0] * cell, p[1] * cell);
            } else {
                arrival += &format!("{},{},{t}\n", p[0] * cell, p[1] * cell);
            }
        }
    }
    crate::output::plot::with_pngs(vec![
        Artifact::json("result.json", file),
        Artifact::new("path.csv", points_csv(&file.path)),
        Artifact::new("arrival.csv", arrival),
        Artifact::new(
            "plan.svg",
            crate::output::plot::plan_svg_with_fronts(
                scenario,
                &[levelset_plot_path(f)],
                &[],
                &levelset_fronts(f),
            ),
        ),
    ])
}
