//! The deterministic baseline (`--algo graph`): how far is a planner's path from the best
//! possible one?
//!
//! Three steps. [`lattice::search`] finds the shortest-time path over a square lattice
//! (A*, obstacles at each edge's arrival time). [`refine`] frees it from the lattice: the
//! path is resampled to a polyline of `legs` straight legs and its waypoints are moved by a
//! local optimizer (coarse to fine: 16, 32, ... legs), timed by the evaluator's own stages,
//! so its time is comparable with every other planner's: the near-optimum over all paths.
//! Then the scenario's own spline family (`m` control points) is fitted to it and polished
//! the same way: the best path GA or QPSO could possibly find. A result's gap to the refined
//! time splits into what the spline family costs and what is left to the optimizer.

pub mod lattice;
pub mod refine;

use std::time::Instant;

use serde::Serialize;

use crate::cpu::{Context, PathTrace, Scratch, evaluate_path};
use crate::evaluate::Evaluation;
use crate::field::VortexField;
use crate::scenario::Scenario;
use crate::spline::{SplineTable, sample_parameters};

pub use lattice::Neighbourhood;
use refine::{MARGIN_CELLS, Objective, Stage};

/// The largest lattice [`baseline`] builds.
const MAX_NODES: f64 = 4e6;

/// How the baseline is computed; the defaults are the issue's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphSettings {
    /// Lattice spacing, cells.
    pub spacing_cells: f64,
    pub neighbourhood: Neighbourhood,
    /// Straight legs of the refined polyline; a power of two times 16 refines level by
    /// level, any other count in one level.
    pub legs: usize,
    /// L-BFGS iterations per stage.
    pub iterations: usize,
}

impl Default for GraphSettings {
    fn default() -> Self {
        GraphSettings {
            spacing_cells: 0.5,
            neighbourhood: Neighbourhood::N16,
            legs: 256,
            iterations: 200,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    #[error("{key}: expected {expected}, got {got}")]
    Setting {
        key: &'static str,
        expected: &'static str,
        got: String,
    },
    #[error(
        "the lattice search found no path from S to D that avoids the obstacles and the \
         currents too strong to cross (spacing {spacing} cells, {neighbours} neighbours)"
    )]
    NoPath { spacing: f64, neighbours: usize },
}

impl GraphSettings {
    pub fn validate(&self, scenario: &Scenario) -> Result<(), GraphError> {
        let bad = |key, expected, got: String| Err(GraphError::Setting { key, expected, got });
        let h = self.spacing_cells;
        let d = &scenario.domain;
        if !(h.is_finite() && h > 0.0 && h <= d.width.min(d.height) / 2.0) {
            return bad(
                "spacing",
                "a number > 0 and at most half the domain's smaller side (cells)",
                h.to_string(),
            );
        }
        // Every node keeps its edge times (8 bytes per neighbour): 4 million nodes of 32
        // neighbours are 1 GiB.
        if (d.width / h + 1.0) * (d.height / h + 1.0) > MAX_NODES {
            return bad(
                "spacing",
                "a spacing that gives at most 4 million lattice nodes",
                h.to_string(),
            );
        }
        if !(2..=4096).contains(&self.legs) {
            return bad("legs", "an integer in 2..=4096", self.legs.to_string());
        }
        if self.iterations == 0 {
            return bad("iterations", "at least 1", "0".into());
        }
        Ok(())
    }

    /// Leg counts of the refinement levels, coarse to fine.
    fn levels(&self) -> Vec<usize> {
        let mut v = vec![self.legs];
        while v[0] % 2 == 0 && v[0] / 2 >= 16 {
            v.insert(0, v[0] / 2);
        }
        v
    }
}

/// One path of the baseline, timed by the reference evaluator.
#[derive(Debug, Clone)]
pub struct TimedPath {
    /// Its family's free control points (cells): waypoints of a polyline, or the spline's.
    pub control_points: Vec<f64>,
    pub trace: PathTrace,
}

impl TimedPath {
    pub fn cost_s(&self) -> f64 {
        self.trace.evaluation.cost_s
    }
}

/// What the baseline found.
#[derive(Debug, Clone)]
pub struct Baseline {
    pub settings: GraphSettings,
    pub lattice: lattice::LatticePath,
    /// The lattice path's time (edges timed by MODEL.md §4 at points every
    /// [`lattice::EDGE_STEP_CELLS`] at most).
    pub lattice_time_s: f64,
    /// The refined polyline (degree-1 family of `legs` legs).
    pub refined: TimedPath,
    pub refined_knots: usize,
    /// The scenario's spline family fitted to the refined path and polished.
    pub spline: TimedPath,
    /// Obstacles the refined path passes at the margin (its clearance from their disc is
    /// within a hundredth of a cell of [`MARGIN_CELLS`]): the ones the optimum is pressed
    /// against.
    pub obstacles_at_margin: Vec<usize>,
    pub lattice_s: f64,
    pub refine_s: f64,
    pub fit_s: f64,
}

/// A result's distance from the baseline, in percent of the refined time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gap {
    /// `(cost - refined) / refined`.
    pub total_pct: f64,
    /// `(spline family - refined) / refined`: what the m-point spline itself costs.
    pub family_pct: Option<f64>,
    /// `(cost - spline family) / refined`: what is left to the optimizer. The two parts
    /// add up to the total.
    pub optimizer_pct: Option<f64>,
}

/// The two times a gap is measured against, all a study needs to keep of the baseline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Reference {
    /// The refined path's time: the near-optimum over all paths.
    pub refined_time_s: f64,
    /// The spline family's best time, `None` when no feasible fit was found.
    pub spline_family_time_s: Option<f64>,
}

impl Reference {
    /// The gap of a cost (s); `None` for an infeasible result.
    pub fn gap(&self, cost_s: f64) -> Option<Gap> {
        if !cost_s.is_finite() {
            return None;
        }
        let r = self.refined_time_s;
        let pct = |x: f64| 100.0 * x / r;
        let fam = self.spline_family_time_s;
        Some(Gap {
            total_pct: pct(cost_s - r),
            family_pct: fam.map(|f| pct(f - r)),
            optimizer_pct: fam.map(|f| pct(cost_s - f)),
        })
    }
}

impl Baseline {
    pub fn refined_time_s(&self) -> f64 {
        self.refined.cost_s()
    }

    /// What gaps are measured against; `None` when even the refinement's fallback (the
    /// lattice path itself) is infeasible as a sampled polyline, so there is nothing to
    /// measure against.
    pub fn reference(&self) -> Option<Reference> {
        let r = self.refined_time_s();
        r.is_finite().then(|| Reference {
            refined_time_s: r,
            spline_family_time_s: self.spline_time_s(),
        })
    }

    /// The spline family's best time, `None` when the polish found no feasible spline.
    pub fn spline_time_s(&self) -> Option<f64> {
        let c = self.spline.cost_s();
        c.is_finite().then_some(c)
    }

    /// The gap of a cost (s) to this baseline; `None` for an infeasible result.
    pub fn gap(&self, cost_s: f64) -> Option<Gap> {
        self.reference()?.gap(cost_s)
    }
}

/// The polyline family of `legs` legs: degree 1, sampled so that every waypoint is a sample
/// point (`k` samples per leg, at least as many in all as the scenario's own knots).
fn polyline_context(scenario: &Scenario, legs: usize) -> (Context, usize) {
    let (ctx, knots, _) = polyline_family(scenario, legs);
    (ctx, knots)
}

/// [`polyline_context`] with its samples per leg.
fn polyline_family(scenario: &Scenario, legs: usize) -> (Context, usize, usize) {
    let per_leg = (scenario.path.knots + 1).div_ceil(legs);
    let knots = per_leg * legs - 1;
    let mut ctx = Context::with_field(scenario, Box::new(VortexField::new(&scenario.current)));
    ctx.table = SplineTable::new(legs + 1, 1, sample_parameters(knots));
    ctx.m = legs - 1;
    (ctx, knots, per_leg)
}

fn timed(ctx: &Context, control_points: Vec<f64>) -> TimedPath {
    let mut s = Scratch::new(ctx);
    let evaluation: Evaluation = evaluate_path(ctx, &control_points, &mut s);
    TimedPath {
        trace: PathTrace {
            points: s.xs.iter().zip(&s.ys).map(|(&x, &y)| [x, y]).collect(),
            times_s: evaluation.travel_time_s.map(|_| s.tau.clone()),
            evaluation,
        },
        control_points,
    }
}

/// The stages of one refinement level: the penalty band narrows with every level so the
/// path can come close to the obstacles it is pressed against.
fn stages(level: usize, last: bool) -> Vec<Stage> {
    let band = (0.5 / 5f64.powi(level as i32)).max(2.0 * MARGIN_CELLS);
    let mut v = vec![Stage { band, hard: true }];
    if last && band > 2.0 * MARGIN_CELLS {
        for b in [0.02, 2.0 * MARGIN_CELLS] {
            if b < band {
                v.push(Stage {
                    band: b,
                    hard: true,
                });
            }
        }
    }
    v
}

/// Computes the baseline for a scenario.
pub fn baseline(scenario: &Scenario, settings: &GraphSettings) -> Result<Baseline, GraphError> {
    settings.validate(scenario)?;
    let t0 = Instant::now();
    let reference = Context::new(scenario);
    let medium = lattice::Medium {
        field: reference.field.as_ref(),
        domain: scenario.domain,
        speed_mps: scenario.speed_mps,
        discs: &reference.discs,
    };
    let grid = lattice::Lattice::new(
        &scenario.domain,
        scenario.start,
        settings.spacing_cells,
        settings.neighbourhood,
    );
    let path = lattice::search(
        &grid,
        &medium,
        scenario.start,
        scenario.goal,
        scenario.current.speed_bound_mps(),
    )
    .ok_or(GraphError::NoPath {
        spacing: settings.spacing_cells,
        neighbours: settings.neighbourhood.count(),
    })?;
    let lattice_time_s = *path.times_s.last().expect("a path ends at D");
    let lattice_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let levels = settings.levels();
    let mut waypoints = refine::resample(&path.points, levels[0]);
    let mut refined = None;
    for (l, &legs) in levels.iter().enumerate() {
        if l > 0 {
            waypoints = refine::subdivide(scenario.start, &waypoints, scenario.goal);
        }
        let (ctx, knots, per_leg) = polyline_family(scenario, legs);
        let obj = Objective::polyline(&ctx, per_leg);
        let last = l + 1 == levels.len();
        obj.polish(&stages(l, last), &mut waypoints, settings.iterations);
        if last {
            refined = Some((timed(&ctx, waypoints.clone()), knots));
        }
    }
    let (mut refined, mut refined_knots) = refined.expect("at least one level");
    if !refined.cost_s().is_finite() {
        // The polish could not clear the obstacles: fall back on the lattice path itself, a
        // polyline through every lattice node.
        let legs = path.points.len() - 1;
        let (ctx, knots) = polyline_context(scenario, legs.max(2));
        let w = if legs >= 2 {
            path.points[1..legs].iter().flatten().copied().collect()
        } else {
            refine::resample(&path.points, 2)
        };
        refined = timed(&ctx, w);
        refined_knots = knots;
    }
    let refine_s = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    let poly = &refined.trace.points;
    let mut cps = refine::fit_spline(&reference, poly);
    let obj = Objective::new(&reference);
    let fit_stages = [0.1, 0.02, 2.0 * MARGIN_CELLS].map(|band| Stage { band, hard: true });
    obj.polish(&fit_stages, &mut cps, settings.iterations);
    let spline = timed(&reference, cps);
    let fit_s = t2.elapsed().as_secs_f64();

    let obstacles_at_margin = match &refined.trace.times_s {
        Some(tau) => reference
            .discs
            .iter()
            .enumerate()
            .filter(|(_, d)| {
                refined.trace.points.iter().zip(tau).any(|(p, &t)| {
                    let (c, r) = d.at(t);
                    (p[0] - c[0]).hypot(p[1] - c[1]) - r < MARGIN_CELLS + 0.01
                })
            })
            .map(|(i, _)| i)
            .collect(),
        None => Vec::new(),
    };
    Ok(Baseline {
        settings: *settings,
        lattice: path,
        lattice_time_s,
        refined,
        refined_knots,
        spline,
        obstacles_at_margin,
        lattice_s,
        refine_s,
        fit_s,
    })
}
