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

mod astar;
pub mod fit;
pub mod lattice;
pub mod layers;
pub mod refine;

use std::time::Instant;

use serde::Serialize;

use crate::evaluation::context::{Context, Scratch};
use crate::evaluation::cpu::PathTrace;
use crate::model::scenario::Scenario;
use crate::model::setting::{SettingError, require};
use crate::model::spline::{SplineTable, sample_parameters};

pub use lattice::Neighbourhood;
use refine::{MARGIN_CELLS, Objective, Stage};

/// The largest lattice [`baseline`] builds.
const MAX_NODES: f64 = 4e6;

/// The most edge times a 3-D lattice keeps (8 bytes each: 200 MB).
const MAX_EDGES_3D: f64 = 2.5e7;

/// Horizontal lattice steps along the domain's longer side in 3-D, where each node has a
/// layer's worth of moves per direction.
const STEPS_3D: f64 = 40.0;

/// The refined polyline's legs in 3-D, where a gradient costs whole paths (the plane's
/// two-leg differences are 2-D).
const LEGS_3D: usize = 64;

/// How the baseline is computed; the defaults are the issue's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphSettings {
    /// Lattice spacing, cells; `None`: 0.5, and in 3-D the domain's longer side over 40.
    pub spacing_cells: Option<f64>,
    pub neighbourhood: Neighbourhood,
    /// Straight legs of the refined polyline; `None`: 256, and 64 in 3-D. The refinement
    /// starts coarse, at this count halved while it stays even and at least 16 (256: 16,
    /// 32, 64, 128, 256 legs).
    pub legs: Option<usize>,
    /// L-BFGS iterations per stage.
    pub iterations: usize,
    /// Also search the lattice with the other two neighbourhoods and refine every route
    /// through the coarse levels, going on with the best: a local refinement cannot move a
    /// path to the other side of an obstacle, and lattices of different moves can disagree
    /// on which side is faster.
    pub routes: bool,
}

impl Default for GraphSettings {
    fn default() -> Self {
        GraphSettings {
            spacing_cells: None,
            neighbourhood: Neighbourhood::N16,
            legs: None,
            iterations: 200,
            routes: true,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    #[error(transparent)]
    Setting(#[from] SettingError),
    #[error(
        "the lattice search found no path from S to D that avoids the obstacles and the \
         currents too strong to cross (spacing {spacing} cells, {neighbours} neighbours)"
    )]
    NoPath { spacing: f64, neighbours: usize },
}

/// The graph flies at one speed: a scenario whose speed is a gene (MODEL.md §21) is refused
/// (a plan's references fly it at `V_max`, [`Scenario::at_top_speed`]).
fn fixed_speed(scenario: &Scenario) -> Result<(), GraphError> {
    Ok(require(
        scenario.endurance.speed_range_mps.is_none(),
        "algo",
        "ga, qpso or cmaes where speed is a gene (vehicle.speed_range_mps): the graph \
         baseline flies at one speed (a plan's references fly at V_max)",
        "graph",
    )?)
}

impl GraphSettings {
    /// The plane's spacing when none is given.
    pub const DEFAULT_SPACING_CELLS: f64 = 0.5;

    /// The plane's legs when none are given.
    pub const DEFAULT_LEGS: usize = 256;

    /// The lattice spacing (cells) on `scenario`.
    pub fn spacing(&self, scenario: &Scenario) -> f64 {
        let d = &scenario.domain;
        self.spacing_cells.unwrap_or(match scenario.depth {
            None => Self::DEFAULT_SPACING_CELLS,
            Some(_) => d.width.max(d.height) / STEPS_3D,
        })
    }

    /// The refined polyline's legs on `scenario`.
    pub fn legs(&self, scenario: &Scenario) -> usize {
        self.legs.unwrap_or(match scenario.depth {
            None => Self::DEFAULT_LEGS,
            Some(_) => LEGS_3D,
        })
    }

    pub fn validate(&self, scenario: &Scenario) -> Result<(), GraphError> {
        let h = self.spacing(scenario);
        let d = &scenario.domain;
        require(
            h.is_finite() && h > 0.0 && h <= d.width.min(d.height) / 2.0,
            "spacing",
            "a number > 0 and at most half the domain's smaller side (cells)",
            h,
        )?;
        // Every node keeps its edge times (8 bytes per neighbour): 4 million nodes of 32
        // neighbours are 1 GiB.
        require(
            (d.width / h + 1.0) * (d.height / h + 1.0) <= MAX_NODES,
            "spacing",
            "a spacing that gives at most 4 million lattice nodes",
            h,
        )?;
        if let Some(depth) = &scenario.depth {
            let plane = lattice::Lattice::new(d, scenario.start, h, self.neighbourhood);
            let levels = scenario.current.levels.as_deref();
            let nl = layers::layer_depths(depth, levels).len();
            let most = if self.routes {
                Neighbourhood::N32
            } else {
                self.neighbourhood
            };
            require(
                layers::edge_count(plane.nodes(), nl, most.count()) as f64 <= MAX_EDGES_3D,
                "spacing",
                "a spacing that gives at most 25 million edges over the depth layers",
                h,
            )?;
        }
        let legs = self.legs(scenario);
        require(
            (2..=4096).contains(&legs),
            "legs",
            "an integer in 2..=4096",
            legs,
        )?;
        require(
            self.iterations >= 1,
            "iterations",
            "at least 1",
            self.iterations,
        )?;
        Ok(())
    }

    /// Leg counts of the refinement levels, coarse to fine.
    fn levels(&self, scenario: &Scenario) -> Vec<usize> {
        let mut v = vec![self.legs(scenario)];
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
    /// The lattice spacing (cells) and the refined polyline's legs used.
    pub spacing_cells: f64,
    pub legs: usize,
    /// A 3-D lattice's depth layers, metres ([`layers`]); `None` in 2-D.
    pub layers_m: Option<Vec<f64>>,
    pub lattice: lattice::LatticePath,
    /// The lattice path's time (edges timed by MODEL.md §4 at points every
    /// [`lattice::EDGE_STEP_CELLS`] at most).
    pub lattice_time_s: f64,
    /// The lattice routes refined (the configured neighbourhood's first) and the one
    /// whose refinement was best, which the refined path continues.
    pub routes: Vec<Route>,
    pub route: usize,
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
    /// Whether it is the 3-D graph over depth layers ([`layers`]): the gap's reference is
    /// then named `graph3d`.
    #[serde(default)]
    pub layered: bool,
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
            layered: self.layers_m.is_some(),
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
fn polyline_family(scenario: &Scenario, legs: usize) -> (Context, usize, usize) {
    polyline_family_sampled(scenario, legs, (scenario.path.knots + 1).div_ceil(legs))
}

/// [`polyline_family`] with `per_leg` samples per leg.
fn polyline_family_sampled(
    scenario: &Scenario,
    legs: usize,
    per_leg: usize,
) -> (Context, usize, usize) {
    let knots = per_leg * legs - 1;
    let mut ctx = Context::new(scenario);
    ctx.table = SplineTable::new(legs + 1, 1, sample_parameters(knots));
    ctx.m = legs - 1;
    (ctx, knots, per_leg)
}

fn timed(ctx: &Context, control_points: Vec<f64>) -> TimedPath {
    TimedPath {
        trace: crate::evaluation::cpu::trace(ctx, &control_points),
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

/// Refines `waypoints` (a polyline of `levels[0]` legs) through the given levels, the
/// `first`-th level of the whole ladder onwards; returns the last level's objective.
fn refine_levels(
    scenario: &Scenario,
    settings: &GraphSettings,
    waypoints: &mut Vec<f64>,
    levels: &[usize],
    first: usize,
    last_of_all: bool,
) -> f64 {
    let mut f = f64::INFINITY;
    let ends = scenario.depth.map(|d| {
        let unit = refine::depth_unit_m(&scenario.domain, d.depth_m);
        let (s, g) = (scenario.start, scenario.goal);
        (
            [s[0], s[1], d.start_m / unit],
            [g[0], g[1], d.goal_m / unit],
        )
    });
    for (i, &legs) in levels.iter().enumerate() {
        match ends {
            None => {
                while waypoints.len() / 2 + 1 < legs {
                    *waypoints = fit::subdivide(scenario.start, waypoints, scenario.goal);
                }
            }
            Some((s, g)) => {
                while waypoints.len() / 3 + 1 < legs {
                    *waypoints = fit::subdivide(s, waypoints, g);
                }
            }
        }
        let (ctx, _, per_leg) = match ends {
            // A coarse 3-D level, whose gradient costs whole paths, samples each leg 8
            // times at most: it only chooses a route and starts the next.
            Some(_) if i + 1 < levels.len() || !last_of_all => polyline_family_sampled(
                scenario,
                legs,
                (scenario.path.knots + 1).div_ceil(legs).min(8),
            ),
            _ => polyline_family(scenario, legs),
        };
        // In 3-D a gradient is whole-path differences (the local one is the plane's).
        let obj = match ends {
            None => Objective::polyline(&ctx, per_leg),
            Some(_) => Objective::new(&ctx),
        };
        let last = last_of_all && i + 1 == levels.len();
        // Pulled clear, a polyline goes on through the finer levels.
        f = obj.polish(
            &stages(first + i, last),
            waypoints,
            settings.iterations,
            true,
        );
    }
    f
}

/// One lattice route the refinement started from.
#[derive(Debug, Clone, Serialize)]
pub struct Route {
    pub neighbours: usize,
    /// The lattice path's time, `None` when this lattice found no path.
    pub lattice_time_s: Option<f64>,
    /// The objective after the coarse refinement levels (travel time plus any penalty).
    pub coarse_s: Option<f64>,
}

/// [`refine_from`]'s bands of the last level of the ladder, whichever it is.
const LAST: usize = usize::MAX;

/// Levels of the ladder every route goes through before one is chosen.
const COARSE_LEVELS: usize = 2;

/// Control points' depths in the refinement's units (`to_units`, [`refine::depth_unit_m`])
/// or in metres, which the evaluator takes, clamped to the domain's as the refinement
/// timed them. Nothing in 2-D.
fn scale_depths(cps: &mut [f64], scenario: &Scenario, to_units: bool) {
    if let Some(d) = scenario.depth {
        let unit = refine::depth_unit_m(&scenario.domain, d.depth_m);
        for z in cps.iter_mut().skip(2).step_by(3) {
            *z = if to_units {
                *z / unit
            } else {
                crate::evaluation::cpu::depth::clamp_depth(*z * unit, d.depth_m)
            };
        }
    }
}

/// `legs - 1` waypoints evenly along a polyline of `points` at `depths` (m, in 3-D), the
/// depths in the refinement's units (metres in one of them being `unit`).
fn waypoints_along(
    points: &[[f64; 2]],
    depths: Option<&[f64]>,
    legs: usize,
    unit: f64,
) -> Vec<f64> {
    match depths {
        None => fit::resample(points, legs),
        Some(z) => {
            let pts: Vec<[f64; 3]> = (points.iter().zip(z))
                .map(|(q, &z)| [q[0], q[1], z / unit])
                .collect();
            fit::resample(&pts, legs)
        }
    }
}

/// [`waypoints_along`] a lattice path.
fn route_waypoints(p: &lattice::LatticePath, legs: usize, unit: f64) -> Vec<f64> {
    waypoints_along(&p.points, p.depths_m.as_deref(), legs, unit)
}

/// A polyline through every node of the lattice path `lp` (at least two legs), timed, and
/// its family's knots: the refined path when the polish cannot clear the obstacles.
fn through_every_node(
    scenario: &Scenario,
    lp: &lattice::LatticePath,
    unit: f64,
) -> (TimedPath, usize) {
    let legs = lp.points.len() - 1;
    let (ctx, knots, _) = polyline_family(scenario, legs.max(2));
    let w = if legs >= 2 {
        match &lp.depths_m {
            None => lp.points[1..legs].iter().flatten().copied().collect(),
            Some(z) => (1..legs)
                .flat_map(|j| [lp.points[j][0], lp.points[j][1], z[j]])
                .collect(),
        }
    } else {
        let mut w = route_waypoints(lp, 2, unit);
        scale_depths(&mut w, scenario, false);
        w
    };
    (timed(&ctx, w), knots)
}

/// The spline family's best near the refined polyline: its fit, polished.
fn spline_fit(
    scenario: &Scenario,
    settings: &GraphSettings,
    reference: &Context,
    refined: &TimedPath,
) -> TimedPath {
    let poly = &refined.trace.points;
    let mut fit = fit::fit_spline(reference, poly, refined.trace.depths_m.as_deref());
    scale_depths(&mut fit, scenario, true);
    let obj = Objective::new(reference);
    let fit_stages = [0.1, 0.02, 2.0 * MARGIN_CELLS].map(|band| Stage { band, hard: true });
    // The spline family's landscape near an obstacle has several local optima: a fit that
    // cuts into one is polished twice (its soft pass run to convergence, and stopped at the
    // first clear path) and the better kept.
    let clear = obj
        .value(fit_stages[0], &fit, &mut Scratch::new(reference))
        .is_finite();
    let variants: &[bool] = if clear { &[true] } else { &[false, true] };
    variants
        .iter()
        .copied()
        .map(|early| {
            let mut cps = fit.clone();
            obj.polish(&fit_stages, &mut cps, settings.iterations, early);
            scale_depths(&mut cps, scenario, false);
            timed(reference, cps)
        })
        .min_by(|a, b| a.cost_s().total_cmp(&b.cost_s()))
        // Over one or two variants, never none.
        .expect("two polishes")
}

/// A path `(points, z)` (`z` in metres, in 3-D) refined through the last of `levels` into a
/// polyline, timed, and its family's knots. Its penalty bands are those of level `bands`
/// of the ladder on ([`LAST`], the last level's alone: a path already near the optimum; 0,
/// the first's: one that may cut into an obstacle by more than the last level's narrow
/// band).
fn refine_from(
    scenario: &Scenario,
    settings: &GraphSettings,
    levels: &[usize],
    points: &[[f64; 2]],
    z: Option<&[f64]>,
    bands: usize,
) -> (TimedPath, usize) {
    let unit = (scenario.depth).map_or(1.0, |d| refine::depth_unit_m(&scenario.domain, d.depth_m));
    let last = levels.len() - 1;
    let mut w = waypoints_along(points, z, levels[last], unit);
    refine_levels(
        scenario,
        settings,
        &mut w,
        &levels[last..],
        bands.min(last),
        true,
    );
    scale_depths(&mut w, scenario, false);
    let (ctx, knots, _) = polyline_family(scenario, levels[last]);
    (timed(&ctx, w), knots)
}

/// A 2-D path found elsewhere (the level set's, tracked back from D), timed by the reference
/// evaluator and refined as the baseline's polyline is.
#[derive(Debug, Clone)]
pub struct Confirmed {
    /// The path as given, resampled to a polyline of the baseline's finest legs.
    pub tracked: TimedPath,
    /// That polyline refined through the finest level ([`baseline`]'s last step); the
    /// tracked one where the refinement found nothing feasible.
    pub refined: TimedPath,
    pub refined_knots: usize,
    /// The scenario's spline family fitted to the refined path and polished.
    pub spline: TimedPath,
    pub wall_s: f64,
}

impl Confirmed {
    /// What gaps are measured against, as a baseline's: `None` when no polyline near the
    /// path is feasible.
    pub fn reference(&self) -> Option<Reference> {
        let r = self.refined.cost_s();
        let s = self.spline.cost_s();
        r.is_finite().then_some(Reference {
            refined_time_s: r,
            spline_family_time_s: s.is_finite().then_some(s),
            layered: false,
        })
    }
}

/// `points` (cells, S first and D last) timed and refined: the check that a path another
/// method calls optimal is as fast as it says, by the evaluator every planner is timed by.
pub fn confirm_path(
    scenario: &Scenario,
    settings: &GraphSettings,
    points: &[[f64; 2]],
) -> Result<Confirmed, GraphError> {
    settings.validate(scenario)?;
    fixed_speed(scenario)?;
    require(
        scenario.depth.is_none(),
        "reference",
        "a 2-D scenario (a path is confirmed in the plane)",
        "levelset",
    )?;
    require(
        points.len() >= 2 && points.iter().flatten().all(|c| c.is_finite()),
        "path",
        "at least two finite points",
        points.len(),
    )?;
    let started = Instant::now();
    let levels = settings.levels(scenario);
    // The ladder ends at the settings' legs.
    let legs = settings.legs(scenario);
    let (ctx, knots, _) = polyline_family(scenario, legs);
    let tracked = timed(&ctx, fit::resample(points, legs));
    // From the widest band: a path tracked along an obstacle's edge may graze it.
    let (mut refined, mut refined_knots) =
        refine_from(scenario, settings, &levels, points, None, 0);
    if !refined.cost_s().is_finite() || tracked.cost_s() < refined.cost_s() {
        (refined, refined_knots) = (tracked.clone(), knots);
    }
    let spline = spline_fit(scenario, settings, &Context::new(scenario), &refined);
    Ok(Confirmed {
        tracked,
        refined,
        refined_knots,
        spline,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The obstacles (indices) the refined path passes within its margin of, at its times.
fn at_margin(reference: &Context, refined: &TimedPath) -> Vec<usize> {
    let depth_at = |i: usize| (refined.trace.depths_m.as_deref()).map_or(0.0, |z| z[i]);
    match &refined.trace.times_s {
        Some(tau) => reference
            .discs
            .iter()
            .enumerate()
            .filter(|(_, d)| {
                refined
                    .trace
                    .points
                    .iter()
                    .zip(tau)
                    .enumerate()
                    .any(|(i, (p, &t))| {
                        let (c, r) = d.at(t);
                        d.spans(depth_at(i))
                            && (p[0] - c[0]).hypot(p[1] - c[1]) - r < MARGIN_CELLS + 0.01
                    })
            })
            .map(|(i, _)| i)
            .collect(),
        None => Vec::new(),
    }
}

/// In 3-D, where the pitch limit's walls can stop the polyline's descent short, the spline
/// family may come out faster than the refined polyline: the polyline is then refined again
/// from the spline's path, so that it stays the near-optimum over all paths (2-D keeps its
/// refined path as it is). Returns the seconds it took.
fn refine_again(
    scenario: &Scenario,
    settings: &GraphSettings,
    levels: &[usize],
    spline: &TimedPath,
    refined: &mut TimedPath,
    refined_knots: &mut usize,
) -> f64 {
    let Some(z) = (spline.trace.depths_m.as_ref()).filter(|_| spline.cost_s() < refined.cost_s())
    else {
        return 0.0;
    };
    let t3 = Instant::now();
    let again = refine_from(
        scenario,
        settings,
        levels,
        &spline.trace.points,
        Some(z),
        LAST,
    );
    if again.0.cost_s() < refined.cost_s() {
        (*refined, *refined_knots) = again;
    }
    t3.elapsed().as_secs_f64()
}

/// Computes the baseline for a scenario: in 3-D over the depth layers ([`layers`]).
pub fn baseline(scenario: &Scenario, settings: &GraphSettings) -> Result<Baseline, GraphError> {
    settings.validate(scenario)?;
    fixed_speed(scenario)?;
    let t0 = Instant::now();
    let reference = Context::new(scenario);
    let spacing = settings.spacing(scenario);
    let unit = (scenario.depth).map_or(1.0, |d| refine::depth_unit_m(&scenario.domain, d.depth_m));
    let layers_m = (reference.depth).map(|d| layers::layer_depths(&d, reference.levels.as_deref()));
    let bound = reference.field.speed_bound_mps()
        + (reference.levels.as_deref()).map_or(0.0, |l| l.peak_speed_mps());
    // The configured neighbourhood first; with `routes`, the others too, since a coarser
    // or finer set of moves may pass an obstacle on its other side.
    let mut hoods = vec![settings.neighbourhood];
    if settings.routes {
        hoods.extend(
            [Neighbourhood::N8, Neighbourhood::N16, Neighbourhood::N32]
                .into_iter()
                .filter(|&n| n != settings.neighbourhood),
        );
    }
    // The searches are independent, each single-threaded where edges are timed lazily (a
    // time-varying field): side by side on the pool, with the same answers in any order.
    use rayon::prelude::*;
    let paths: Vec<Option<lattice::LatticePath>> = hoods
        .par_iter()
        .map(|&nb| {
            let grid = lattice::Lattice::new(&scenario.domain, scenario.start, spacing, nb);
            match &layers_m {
                None => lattice::search(&grid, &reference, bound),
                Some(z) => layers::search(&grid, z, &reference, bound),
            }
        })
        .collect();
    let Some(path) = paths[0].clone() else {
        return Err(GraphError::NoPath {
            spacing,
            neighbours: settings.neighbourhood.count(),
        });
    };
    // A lattice path holds S and D (distinct, so at least two nodes) with a time each.
    let lattice_time_s = *path.times_s.last().expect("a path ends at D");
    let lattice_s = t0.elapsed().as_secs_f64();

    // Every route through the coarse levels; the best goes on through the fine ones.
    let t1 = Instant::now();
    let levels = settings.levels(scenario);
    // The levels every route goes through, and the fine ones only the best one does. With a
    // single level there are no fine ones, so the routes' level is also the last: it gets the
    // final narrow stages that let the path come to the obstacles' margin.
    let (head, rest) = levels.split_at(COARSE_LEVELS.min(levels.len() - 1).max(1));
    let mut routes = Vec::new();
    let mut best: Option<(f64, usize, Vec<f64>)> = None;
    for (i, p) in paths.iter().enumerate() {
        let mut route = Route {
            neighbours: hoods[i].count(),
            lattice_time_s: p.as_ref().map(|p| *p.times_s.last().expect("ends at D")),
            coarse_s: None,
        };
        if let Some(p) = p {
            let mut w = route_waypoints(p, levels[0], unit);
            let f = refine_levels(scenario, settings, &mut w, head, 0, rest.is_empty());
            route.coarse_s = f.is_finite().then_some(f);
            if best.as_ref().is_none_or(|b| f < b.0) {
                best = Some((f, i, w));
            }
        }
        routes.push(route);
    }
    // `paths[0]` is Some (checked above), so the loop set `best` at least once.
    let (_, chosen, mut waypoints) = best.expect("the first route exists");
    refine_levels(scenario, settings, &mut waypoints, rest, head.len(), true);
    scale_depths(&mut waypoints, scenario, false);
    let (ctx, knots, _) = polyline_family(scenario, *levels.last().expect("a level"));
    let mut refined = timed(&ctx, waypoints);
    let mut refined_knots = knots;
    if !refined.cost_s().is_finite() {
        // The polish could not clear the obstacles: fall back on the lattice path itself.
        let lp = paths[chosen].as_ref().expect("the chosen route exists");
        (refined, refined_knots) = through_every_node(scenario, lp, unit);
    }
    let mut refine_s = t1.elapsed().as_secs_f64();

    let t2 = Instant::now();
    let spline = spline_fit(scenario, settings, &reference, &refined);
    let fit_s = t2.elapsed().as_secs_f64();
    refine_s += refine_again(
        scenario,
        settings,
        &levels,
        &spline,
        &mut refined,
        &mut refined_knots,
    );

    let obstacles_at_margin = at_margin(&reference, &refined);
    Ok(Baseline {
        settings: *settings,
        spacing_cells: spacing,
        legs: settings.legs(scenario),
        layers_m,
        lattice: path,
        lattice_time_s,
        routes,
        route: chosen,
        refined,
        refined_knots,
        spline,
        obstacles_at_margin,
        lattice_s,
        refine_s,
        fit_s,
    })
}
