//! Flying a plan in the truth and re-planning as the ocean turns out different (MODEL.md §16).
//!
//! The planner only ever sees the forecast. [`fly`] moves the vehicle along a planned
//! polyline in the truth's current, keeping the geometry and letting the timing change;
//! [`observe`] builds the scenario a re-plan at epoch `t_k` sees (start at the vehicle's truth
//! position, obstacles as observed then, the forecast's current from `t_k` on); [`check_pair`]
//! makes sure forecast and truth describe the same mission; [`run`] is the loop that plans,
//! flies and re-plans, on one evaluator for all its plans.

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::evaluation::context::Context;
use crate::evaluation::cpu::{PathTrace, PolylineBuf, walk_polyline};
use crate::evaluation::{EvalError, Evaluator, Failure};
use crate::model::field::cftime;
use crate::model::scenario::{Obstacle, Scenario, ScenarioId};
use crate::planning::graph::fit::{arc_lengths, fit_spline};
use crate::planning::{
    Observer, PlanDetail, PlanOptions, PlanResult, PlannerError, Silent, plan_detailed,
};

/// Forecast and truth that do not describe the same mission: the truth's key and why.
#[derive(Debug, thiserror::Error)]
#[error("key `{key}`: expected the forecast's {forecast}, got {truth}")]
pub struct PairError {
    pub key: String,
    pub forecast: String,
    pub truth: String,
}

/// Checks that the truth has the forecast's domain, vehicle, mission, path family and
/// obstacles (the same ones, each with its own truth), MODEL.md §16.
pub fn check_pair(forecast: &Scenario, truth: &Scenario) -> Result<(), PairError> {
    let same = |key: &str, f: String, t: String| {
        if f == t {
            Ok(())
        } else {
            Err(PairError {
                key: key.into(),
                forecast: f,
                truth: t,
            })
        }
    };
    let (f, t) = (forecast, truth);
    let point = |p: [f64; 2]| format!("[{}, {}]", p[0], p[1]);
    let lonlat = |p: Option<[f64; 2]>| p.map_or("none".to_string(), point);
    let family = |p: &crate::model::scenario::PathSpec| {
        format!(
            "control_points {}, knots {}, degree {}",
            p.control_points, p.knots, p.degree
        )
    };
    same(
        "domain.width",
        f.domain.width.to_string(),
        t.domain.width.to_string(),
    )?;
    same(
        "domain.height",
        f.domain.height.to_string(),
        t.domain.height.to_string(),
    )?;
    same(
        "domain.cell_size_m",
        f.domain.cell_size_m.to_string(),
        t.domain.cell_size_m.to_string(),
    )?;
    same(
        "domain.origin_lonlat",
        lonlat(f.origin_lonlat),
        lonlat(t.origin_lonlat),
    )?;
    // Cells are the same place on the globe only through the same frame (MODEL.md §17).
    let frame = |s: &Scenario| {
        let id = ScenarioId::of(s);
        match (id.proj, id.origin_xy) {
            (Some(p), Some(o)) => format!("`{p}` with cell (0, 0) at {}", point(o)),
            _ => "no grid mapping".to_string(),
        }
    };
    same("current.grid (its grid_mapping)", frame(f), frame(t))?;
    same(
        "vehicle.speed_mps",
        f.speed_mps.to_string(),
        t.speed_mps.to_string(),
    )?;
    // The plan's speeds are flown in the truth, and spent by the truth's power model.
    same(
        "vehicle.speed_range_mps",
        format!("{:?}", f.endurance.speed_range_mps),
        format!("{:?}", t.endurance.speed_range_mps),
    )?;
    let power = |s: &Scenario| {
        s.endurance.power.map_or("none".to_string(), |p| {
            format!("hotel_w {}, k {}", p.hotel_w, p.k)
        })
    };
    same("vehicle.power", power(f), power(t))?;
    // A 3-D pair has the same depths (MODEL.md §19); a 2-D one has none.
    let depth = |s: &Scenario| {
        s.depth.map_or("none (2-D)".to_string(), |d| {
            format!(
                "depth_m {}, start_depth_m {}, goal_depth_m {}, max_pitch_deg {}",
                d.depth_m, d.start_m, d.goal_m, d.max_pitch_deg
            )
        })
    };
    same("domain.depth_m", depth(f), depth(t))?;
    same("mission.start", point(f.start), point(t.start))?;
    same("mission.goal", point(f.goal), point(t.goal))?;
    // Only a start time both files know (from a grid) must agree.
    if let (Some(a), Some(b)) = (f.start_epoch, t.start_epoch) {
        same("mission.start_time", cftime::format(a), cftime::format(b))?;
    }
    same("path", family(&f.path), family(&t.path))?;
    same(
        "obstacles",
        format!("{} obstacles", f.obstacles.len()),
        format!("{} obstacles", t.obstacles.len()),
    )
}

/// How a flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// At D.
    Arrived,
    /// Ended by the truth: `land`, `current_too_strong` or `collision`.
    Failed { reason: Failure },
    /// Stopped at the re-planning epoch, at `at` (cells; `at_depth_m` in 3-D, else 0), on
    /// its way to the polyline's point `next`: the rest of the plan is `at` and the points
    /// from `next` on.
    Paused {
        at: [f64; 2],
        at_depth_m: f64,
        next: usize,
    },
}

/// What one flight along a polyline did: the points reached with their truth times.
#[derive(Debug, Clone)]
pub struct Leg {
    /// `[x_cells, y_cells, t_s]` from the polyline's first point (at `t0`) on.
    pub track: Vec<[f64; 3]>,
    /// Each track point's depth, m, in 3-D (empty in 2-D).
    pub depths: Vec<f64>,
    pub outcome: Outcome,
    /// The energy spent from the mission's start to the leg's end, Wh, where the truth has
    /// `[vehicle.power]` (MODEL.md §21).
    pub spent_wh: Option<f64>,
}

/// Flies the polyline `points` in the truth (`truth`'s current, domain and obstacle
/// discs) from `t0`, MODEL.md §16: segment by segment, each in the truth's current at its
/// midpoint when the vehicle passes it (MODEL.md §15's predictor step), each point tested
/// against the truth's discs at its arrival. Stops at the first failure, at the last point,
/// or at `until` (the vehicle's position then interpolated along its segment, where its
/// ground speed is constant). A 3-D path (`depths`, m, one per point) is flown by §19's
/// rules: the current at each midpoint's depth, the pitch limit, obstacles between their
/// depths and the floor.
pub fn fly(
    truth: &Context,
    points: &[[f64; 2]],
    depths: Option<&[f64]>,
    t0: f64,
    until: f64,
) -> Leg {
    fly_with(truth, points, depths, None, t0, until, 0.0)
}

/// [`fly`] with each piece at its own through-water speed (`speeds`, m/s, one per piece,
/// where speed is a gene, MODEL.md §21) and `spent_wh` spent before `t0`: the battery then
/// runs out where the energy spent reaches it, within the piece where it does.
pub fn fly_with(
    truth: &Context,
    points: &[[f64; 2]],
    depths: Option<&[f64]>,
    speeds: Option<&[f64]>,
    t0: f64,
    until: f64,
    spent_wh: f64,
) -> Leg {
    let z = |i: usize| depths.map_or(0.0, |d| d[i]);
    // At one speed the battery runs out `battery / P(V)` into the mission (MODEL.md §21):
    // the flight stops there, failed, unless it pauses or arrives first.
    let empty_s = match speeds {
        None => truth.endurance.empty_after_s(truth.speed_mps),
        Some(_) => f64::INFINITY,
    };
    let (until, runs_out) = if empty_s < until {
        (empty_s, true)
    } else {
        (until, false)
    };
    // At several speeds, the energy spent so far and each piece's.
    let mut spent = spent_wh;
    let piece_wh = |i: usize, dt: f64| match (speeds, truth.endurance.power) {
        (Some(v), Some(p)) => dt * p.watts(v[i]) / crate::model::endurance::J_PER_WH,
        _ => 0.0,
    };
    // A plan the evaluator found within its battery (to the last Wh, where the battery
    // binds) must not run out in a truth that is its forecast for the rounding of a sum
    // taken piece by piece: it runs out only past a relative 1e-9 of slack, and then where
    // the battery itself is spent.
    let battery = truth.endurance.battery_wh.unwrap_or(f64::INFINITY);
    let slack = battery * (1.0 + 1e-9);
    let mut track = vec![[points[0][0], points[0][1], t0]];
    let mut track_z = vec![z(0)];
    let mut outcome = Outcome::Arrived;
    let each = |i: usize, t: f64, dt: f64| {
        let (a, b) = (points[i], points[i + 1]);
        let e = piece_wh(i, dt);
        // Where the piece is cut: at `until`, or earlier where the battery runs out.
        let mut cut = (t + dt > until && dt > 0.0).then(|| ((until - t) / dt, until, runs_out));
        if spent + e > slack && e > 0.0 {
            let f = ((battery - spent) / e).max(0.0);
            if cut.is_none_or(|(g, _, _)| f < g) {
                cut = Some((f, t + f * dt, true));
            }
        }
        if let Some((f, t_cut, runs_out)) = cut {
            spent += f * e;
            let at = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
            let at_depth_m = z(i) + f * (z(i + 1) - z(i));
            track.push([at[0], at[1], t_cut]);
            track_z.push(at_depth_m);
            outcome = if runs_out {
                Outcome::Failed {
                    reason: Failure::Battery,
                }
            } else {
                Outcome::Paused {
                    at,
                    at_depth_m,
                    next: i + 1,
                }
            };
            return ControlFlow::Break(());
        }
        spent += e;
        let (t, zb) = (t + dt, z(i + 1));
        track.push([b[0], b[1], t]);
        track_z.push(zb);
        match point_failure(truth, b, zb, t) {
            Some(reason) => {
                outcome = Outcome::Failed { reason };
                ControlFlow::Break(())
            }
            None => ControlFlow::Continue(()),
        }
    };
    let mut buf = PolylineBuf::default();
    let walked = walk_polyline(truth, points, depths, speeds, &mut buf, 0.0, t0, each);
    if let Err((i, reason)) = walked {
        // A land midpoint's current in 2-D is NaN, which no piece can cross; land is named
        // first.
        let land = reason == Failure::CurrentTooStrong
            && depths.is_none()
            && truth.field.has_land()
            && truth.field.is_land(buf.midpoint(i));
        let reason = if land { Failure::Land } else { reason };
        outcome = Outcome::Failed { reason };
    }
    // Arrived, but after the deadline (MODEL.md §21).
    let arrival = track.last().map_or(t0, |p| p[2]);
    if outcome == Outcome::Arrived && truth.endurance.deadline_s.is_some_and(|d| arrival > d) {
        outcome = Outcome::Failed {
            reason: Failure::Late,
        };
    }
    if depths.is_none() {
        track_z.clear();
    }
    let spent_wh = match speeds {
        Some(_) => truth.endurance.power.map(|_| spent),
        None => (truth.endurance).energy_wh(track.last().map_or(t0, |p| p[2]), truth.speed_mps),
    };
    Leg {
        track,
        depths: track_z,
        outcome,
        spent_wh,
    }
}

/// Why a flight ends at point `b` (depth `zb`) reached at `t`: outside the domain or the
/// water column, or in one of the truth's discs there then.
fn point_failure(truth: &Context, b: [f64; 2], zb: f64, t: f64) -> Option<Failure> {
    let bottom = truth.depth.map_or(0.0, |d| d.depth_m);
    let hit = truth.discs.iter().any(|d| {
        let (cen, r) = d.at(t);
        d.spans(zb) && (b[0] - cen[0]).powi(2) + (b[1] - cen[1]).powi(2) <= r * r
    });
    if !truth.domain.contains(b) || !(0.0..=bottom).contains(&zb) {
        Some(Failure::OutOfDomain)
    } else if hit {
        Some(Failure::Collision)
    } else {
        None
    }
}

/// The scenario a re-plan at epoch `t_k` (s of mission time) sees, with the vehicle at `at`
/// (cells), MODEL.md §16: start there; every obstacle as observed then (centre and
/// velocity as the truth has them at `t_k`, `sigma` as in the truth, growth as in the
/// forecast); the forecast's current from `t_k` on; the deadline `t_k` nearer and the
/// battery less `spent_wh` (MODEL.md §21; `t_k` of power at one speed when `None`). The new
/// plan's `t = 0` is `t_k`. (The plan keeps its clearance around the observed discs:
/// `PlanOptions::clearance_m`.)
pub fn observe(
    forecast: &Scenario,
    truth: &Scenario,
    (t_k, spent_wh): (f64, Option<f64>),
    at: [f64; 2],
    at_depth_m: Option<f64>,
) -> Scenario {
    let mut s = forecast.clone();
    s.start = at;
    // What is left of the deadline and the battery after t_k of flight (MODEL.md §21).
    s.endurance = match spent_wh {
        Some(wh) => forecast.endurance.after_spending(t_k, wh),
        None => forecast.endurance.after(t_k, forecast.speed_mps),
    };
    if let (Some(d), Some(z)) = (&mut s.depth, at_depth_m) {
        d.start_m = z;
    }
    let bearing = s.goal_bearing_deg();
    s.path.theta_deg = [bearing - 90.0, bearing + 90.0];
    let cell = s.domain.cell_size_m;
    s.obstacles = forecast
        .obstacles
        .iter()
        .zip(&truth.obstacles)
        .map(|(f, t)| {
            let (centre, _) = t.disc_at(t_k, cell);
            Obstacle {
                center: centre,
                sigma: t.sigma,
                growth_mps: f.growth_mps,
                velocity_mps: t.velocity_mps,
                depth_m: t.depth_m,
            }
        })
        .collect();
    let shifted = |g: &Arc<crate::model::field::grid::Grid>| {
        let mut g = (**g).clone();
        g.times_s.iter_mut().for_each(|x| *x -= t_k);
        g.origin.start_epoch += t_k;
        Arc::new(g)
    };
    if let Some(g) = &forecast.current.grid
        && !g.is_steady()
    {
        s.current.grid = Some(shifted(g));
        // An ensemble's members (MODEL.md §20) share the grid's time axis.
        if let Some(m) = &forecast.current.members {
            s.current.members = Some(Arc::new(m.iter().map(shifted).collect()));
        }
    }
    // A 3-D grid's levels (its first level is `grid`) from t_k on too.
    if let Some(l) = &forecast.current.levels
        && !l.is_steady()
    {
        let mut l = (**l).clone();
        l.grids = l.grids.iter().map(shifted).collect();
        s.current.grid = l.grids.first().cloned();
        s.current.levels = Some(Arc::new(l));
        // A 3-D ensemble's members, every level of each.
        if let Some(m) = &forecast.current.member_levels {
            let each = m.iter().map(|l| {
                let mut l = (**l).clone();
                l.grids = l.grids.iter().map(shifted).collect();
                Arc::new(l)
            });
            let each: Vec<_> = each.collect();
            s.current.members = Some(Arc::new(each.iter().map(|l| l.grids[0].clone()).collect()));
            s.current.member_levels = Some(Arc::new(each));
        }
    }
    s.start_epoch = forecast.start_epoch.map(|e| e + t_k);
    s
}

/// Everything [`run`] needs besides the two scenarios.
#[derive(Debug, Clone, Default)]
pub struct MissionOptions {
    /// How every plan is made (the first on the forecast, each re-plan on what is observed).
    pub plan: PlanOptions,
    /// Re-plan every this many seconds of mission time; `None` flies the first plan alone.
    pub replan_every_s: Option<f64>,
    /// At every re-plan also plan from scratch at the same budget and record its predicted
    /// arrival beside the warm start's (the warm plan is flown).
    pub also_cold: bool,
}

/// One plan the mission made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanEntry {
    /// Mission time the plan was made at, s.
    pub epoch_s: f64,
    /// Where the vehicle was (cells), and in 3-D how deep (m).
    pub start: [f64; 2],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_depth_m: Option<f64>,
    /// The plan's own travel time from `start`, s, and the arrival it predicts.
    pub predicted_time_s: Option<f64>,
    pub predicted_arrival_s: Option<f64>,
    pub feasible: bool,
    /// Whether it was flown (an infeasible re-plan leaves the previous plan in force).
    pub adopted: bool,
    /// Whether the rest of the previous plan was among its first guesses.
    pub warm_start: bool,
    /// With `also_cold`: the predicted arrival of a plan from scratch at the same budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cold_predicted_arrival_s: Option<Option<f64>>,
    pub evaluations: u64,
    pub control_points: Vec<Vec<f64>>,
}

/// A flight through the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    pub succeeded: bool,
    pub failure: Option<Failure>,
    /// The truth arrival time at D, s; `None` when the mission failed.
    pub executed_time_s: Option<f64>,
    /// `[x_cells, y_cells, t_s]` from S, with the truth arrival times.
    pub track: Vec<[f64; 3]>,
    /// In 3-D, each track point's depth, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_depths_m: Option<Vec<f64>>,
    /// The energy the flight spent, Wh, where the truth has `[vehicle.power]` (MODEL.md
    /// §21).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub energy_wh: Option<f64>,
}

impl Flight {
    /// A flight's record: its track, `depths` (one per track point; empty in 2-D), how it
    /// ended and what it spent.
    fn new(
        track: Vec<[f64; 3]>,
        depths: Vec<f64>,
        outcome: Outcome,
        spent_wh: Option<f64>,
    ) -> Flight {
        let failure = match outcome {
            Outcome::Failed { reason } => Some(reason),
            _ => None,
        };
        let succeeded = outcome == Outcome::Arrived;
        Flight {
            succeeded,
            failure,
            executed_time_s: succeeded.then(|| track.last().map_or(0.0, |p| p[2])),
            energy_wh: spent_wh,
            track,
            track_depths_m: (!depths.is_empty()).then_some(depths),
        }
    }
}

/// What a mission did, as `mission.json` holds it. `plan_traces` (the adopted plans' paths,
/// each with its epoch, for the figure) is not serialised.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MissionResult {
    pub forecast: ScenarioId,
    pub truth: ScenarioId,
    pub replan_every_s: Option<f64>,
    /// `l / V`: the straight line in still water.
    pub open_water_time_s: f64,
    #[serde(flatten)]
    pub flown: Flight,
    pub plans: Vec<PlanEntry>,
    pub once: Flight,
    /// Where the flight starts before a time-varying forecast's (or truth's) first frame or
    /// lasts past its last, so that a frame's current was held (warned on stderr too).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forecast_coverage: Option<crate::model::field::grid::Coverage>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth_coverage: Option<crate::model::field::grid::Coverage>,
    pub wall_s: f64,
    #[serde(skip)]
    pub plan_traces: Vec<(f64, PathTrace)>,
}

#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// An option out of range; the message starts with the option's name.
    #[error("{option}: expected {expected}, got {got}")]
    Option {
        option: &'static str,
        expected: &'static str,
        got: f64,
    },
    #[error("{file}: {cause}")]
    Pair { file: String, cause: PairError },
    /// Nothing was flown.
    #[error("the first plan, on the forecast, fails by {0}; nothing was flown or written")]
    FirstPlanInfeasible(&'static str),
    #[error(transparent)]
    Plan(#[from] PlannerError),
    #[error(transparent)]
    Eval(#[from] EvalError),
}

/// Checks the options that are the mission's own (the planner checks its own).
fn check_options(options: &MissionOptions) -> Result<(), MissionError> {
    if let Some(dt) = options.replan_every_s
        && !(dt.is_finite() && dt > 0.0)
    {
        return Err(MissionError::Option {
            option: "replan_every_s",
            expected: "a positive number of seconds",
            got: dt,
        });
    }
    Ok(())
}

/// Flies a mission (MODEL.md §16) on an evaluator of `options.plan.backend`, silently.
pub fn run(
    forecast: &Scenario,
    truth: &Scenario,
    options: &MissionOptions,
) -> Result<MissionResult, MissionError> {
    check_options(options)?;
    let mut ev = crate::planning::evaluator(options.plan.backend, forecast)?;
    run_with(forecast, truth, options, ev.as_mut(), &mut Silent)
}

/// [`run`] on `ev` (made for `forecast`; every re-plan reuses it), telling `observer` how it
/// goes: plans on the forecast, flies in the truth, re-plans every `replan_every_s` from the
/// vehicle's truth position with the obstacles observed then, and flies the first plan alone
/// beside it for comparison.
pub fn run_with(
    forecast: &Scenario,
    truth: &Scenario,
    options: &MissionOptions,
    ev: &mut dyn Evaluator,
    observer: &mut dyn Observer,
) -> Result<MissionResult, MissionError> {
    let started = Instant::now();
    check_options(options)?;
    check_pair(forecast, truth).map_err(|cause| MissionError::Pair {
        file: ScenarioId::of(truth).file,
        cause,
    })?;
    let truth_ctx = Context::new(truth);
    let mut planner = Planner {
        ev,
        observer,
        base: options.plan.clone(),
    };

    // The first plan, on the forecast; flown once as it is, and the start of the mission.
    let (first, first_best, first_trace) = planner.first(forecast)?;
    let once = fly_once(&truth_ctx, &first_trace);
    // The time to arrive, whatever the objective minimised (an energy plan's cost is Wh).
    let first_time = first_best.travel_time_s.unwrap_or(first_best.cost_s);

    let start_z = forecast.depth.map(|d| d.start_m);
    let mut plans = vec![entry(0.0, forecast.start, start_z, &first, true, false)];
    let mut route = Route::of(&first_trace);
    let mut spent_wh = None;
    let three_d = forecast.depth.is_some();
    let mut plan_traces = vec![(0.0, first_trace)];
    let mut track: Vec<[f64; 3]> = Vec::new();
    let mut track_z: Vec<f64> = Vec::new();
    let mut t = 0.0;
    // A bound on the epochs, so that a tiny `replan_every_s` cannot run for ever: the
    // mission may last at most 20 times the plan-once time, or 1000 epochs.
    let horizon = 20.0 * first_time.max(1.0);
    let outcome = loop {
        let until = match options.replan_every_s {
            Some(dt) if t + dt < horizon && plans.len() < 1000 => t + dt,
            _ => f64::INFINITY,
        };
        let Leg {
            track: leg,
            depths,
            outcome,
            spent_wh: spent,
        } = fly_with(
            &truth_ctx,
            &route.points,
            three_d.then_some(&route.depths[..]),
            route.speeds.as_deref(),
            t,
            until,
            spent_wh.unwrap_or(0.0),
        );
        spent_wh = spent;
        let skip = usize::from(!track.is_empty());
        track.extend(leg.into_iter().skip(skip));
        track_z.extend(depths.into_iter().skip(skip));
        let Outcome::Paused {
            at,
            at_depth_m,
            next,
        } = outcome
        else {
            break outcome;
        };
        t = until;
        let at_z = three_d.then_some(at_depth_m);
        let rest = route.rest(next, at, at_z);
        if polyline_length(&rest.points) < 1e-3 {
            route = rest;
            continue;
        }
        // At several speeds the battery left is what the flight spent; at one, `t` of power.
        let spent = route.speeds.as_ref().and(spent_wh);
        let seen = observe(forecast, truth, (t, spent), at, at_z);
        let warm = warm_start(&seen, &rest, at_z.is_some());
        let note = replan_note(plans.len(), t, at);
        let (e, trace) = planner.replan(&seen, warm, &note, (t, at, at_z), options.also_cold)?;
        let adopt = e.adopted;
        plans.push(e);
        if adopt {
            route = Route::of(&trace);
            plan_traces.push((t, trace));
        } else {
            route = rest;
        }
    };
    let flown = Flight::new(track, track_z, outcome, spent_wh);
    let duration = flown.track.last().map_or(0.0, |p| p[2]);
    let forecast_coverage = coverage(
        forecast,
        duration,
        "the mission (on the forecast)",
        observer,
    );
    let truth_coverage = coverage(truth, duration, "the mission (in the truth)", observer);
    Ok(MissionResult {
        forecast: ScenarioId::of(forecast),
        truth: ScenarioId::of(truth),
        replan_every_s: options.replan_every_s,
        open_water_time_s: forecast.straight_distance_m() / forecast.speed_mps,
        flown,
        plans,
        once,
        forecast_coverage,
        truth_coverage,
        wall_s: started.elapsed().as_secs_f64(),
        plan_traces,
    })
}

/// The mission's planner: every plan on one evaluator, told to one observer, with the
/// mission's options but for the warm starts.
struct Planner<'a> {
    ev: &'a mut dyn Evaluator,
    observer: &'a mut dyn Observer,
    base: PlanOptions,
}

impl Planner<'_> {
    /// The first plan, on the forecast: its result, its best evaluation and its path; an
    /// error where it is infeasible, and nothing is flown.
    fn first(
        &mut self,
        forecast: &Scenario,
    ) -> Result<(PlanResult, crate::Evaluation, PathTrace), MissionError> {
        let note = "mission: the first plan, on the forecast";
        let (first, detail) = self.plan(forecast, Vec::new(), note)?;
        let (best, trace) = (detail.run.best, detail.trace);
        if !best.feasible() {
            return Err(MissionError::FirstPlanInfeasible(
                best.failure.map_or("unevaluated", |f| f.as_str()),
            ));
        }
        Ok((first, best, trace))
    }

    /// A plan on `scenario` from the warm starts `warm`, announced by `note`.
    fn plan(
        &mut self,
        scenario: &Scenario,
        warm: Vec<Vec<f64>>,
        note: &str,
    ) -> Result<(PlanResult, PlanDetail), MissionError> {
        self.observer.note(note);
        self.ev.set_scenario(scenario)?;
        let opts = PlanOptions {
            warm_starts: warm,
            ..self.base.clone()
        };
        Ok(plan_detailed(scenario, &opts, self.ev, self.observer)?)
    }

    /// A re-plan at `(t, at, at_z)` on the scenario as observed, warm-started from what is
    /// left of the route (and, with `also_cold`, its twin from scratch): its entry, and its
    /// path where it is feasible and so adopted.
    fn replan(
        &mut self,
        seen: &Scenario,
        warm: Vec<f64>,
        note: &str,
        (t, at, at_z): (f64, [f64; 2], Option<f64>),
        also_cold: bool,
    ) -> Result<(PlanEntry, PathTrace), MissionError> {
        let (solved, detail) = self.plan(seen, vec![warm], note)?;
        let adopt = detail.run.best.feasible();
        let mut e = entry(t, at, at_z, &solved, adopt, true);
        if also_cold {
            let (_, cold) = self.plan(seen, Vec::new(), "mission: its cold twin, from scratch")?;
            let b = cold.run.best;
            let time = b.travel_time_s.unwrap_or(b.cost_s);
            e.cold_predicted_arrival_s = Some(b.feasible().then_some(t + time));
        }
        Ok((e, detail.trace))
    }
}

/// The first plan flown alone in the truth, to its end: the mission's comparison.
fn fly_once(truth: &Context, plan: &PathTrace) -> Flight {
    let leg = fly_with(
        truth,
        &plan.points,
        plan.depths_m.as_deref(),
        plan.speeds_mps.as_deref(),
        0.0,
        f64::INFINITY,
        0.0,
    );
    Flight::new(leg.track, leg.depths, leg.outcome, leg.spent_wh)
}

/// What the observer is told of re-plan `n` at mission time `t` from `at`.
fn replan_note(n: usize, t: f64, at: [f64; 2]) -> String {
    format!(
        "mission: re-plan {n} at {t:.0} s of mission time, from ({:.2}, {:.2}) cells",
        at[0], at[1]
    )
}

/// What the vehicle follows: the polyline (cells), its depths (m, one per point; empty in
/// 2-D) and, where speed is a gene (MODEL.md §21), its pieces' through-water speeds.
struct Route {
    points: Vec<[f64; 2]>,
    depths: Vec<f64>,
    speeds: Option<Vec<f64>>,
}

impl Route {
    fn of(plan: &PathTrace) -> Route {
        Route {
            points: plan.points.clone(),
            depths: plan.depths_m.clone().unwrap_or_default(),
            speeds: plan.speeds_mps.clone(),
        }
    }

    /// What is left from the pause point `at` (at depth `at_z` in 3-D), before point
    /// `next`: the piece the vehicle is on keeps its speed.
    fn rest(&self, next: usize, at: [f64; 2], at_z: Option<f64>) -> Route {
        let mut points = vec![at];
        points.extend_from_slice(&self.points[next..]);
        let mut depths = Vec::new();
        if let Some(z) = at_z {
            depths.push(z);
            depths.extend_from_slice(&self.depths[next..]);
        }
        let speeds = (self.speeds.as_ref()).map(|v| v[next - 1..].to_vec());
        Route {
            points,
            depths,
            speeds,
        }
    }
}

/// A polyline's length, cells.
fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

/// A re-plan's warm start: the spline family's fit to what is left of the route (with its
/// depths in 3-D), on the scenario as observed; where speed is a gene, each control point
/// takes the speed of the piece at its share of the route's length, within the range.
fn warm_start(seen: &Scenario, rest: &Route, three_d: bool) -> Vec<f64> {
    let ctx = Context::new(seen);
    let fit = fit_spline(&ctx, &rest.points, three_d.then_some(&rest.depths[..]));
    let (Some(v), Some([lo, hi])) = (&rest.speeds, seen.endurance.speed_range_mps) else {
        return fit;
    };
    let per = fit.len() / ctx.m.max(1);
    let cum = arc_lengths(&rest.points);
    let total = cum.last().copied().unwrap_or(0.0);
    // The first piece whose end reaches `share` of the length (the last past it).
    let speed_at = |share: f64| {
        let i = cum[1..].partition_point(|&c| c < share * total);
        v.get(i).or(v.last()).copied().unwrap_or(hi)
    };
    (fit.chunks(per).enumerate())
        .flat_map(|(j, c)| {
            let share = (j + 1) as f64 / (ctx.m + 1) as f64;
            c.iter().copied().chain([speed_at(share).clamp(lo, hi)])
        })
        .collect()
}

/// How much of a mission of `duration_s` the scenario's forecast grid covers (`None`
/// without a grid), its warnings told to `observer`.
fn coverage(
    s: &Scenario,
    duration_s: f64,
    what: &str,
    observer: &mut dyn Observer,
) -> Option<crate::model::field::grid::Coverage> {
    let c = s.current.grid.as_ref()?.coverage(duration_s)?;
    for w in c.warnings(what) {
        observer.warning(&w);
    }
    Some(c)
}

fn entry(
    epoch: f64,
    start: [f64; 2],
    start_depth_m: Option<f64>,
    r: &PlanResult,
    adopted: bool,
    warm: bool,
) -> PlanEntry {
    // The predicted time, whatever the plan minimised (an energy plan's cost is Wh).
    let t = match r.settings.objective.as_deref() {
        Some("energy") => r.travel_time_s.filter(|_| r.feasible),
        _ => r.best_cost_s,
    };
    PlanEntry {
        epoch_s: epoch,
        start,
        start_depth_m,
        predicted_time_s: t,
        predicted_arrival_s: t.map(|t| epoch + t),
        feasible: r.feasible,
        adopted,
        warm_start: warm,
        cold_predicted_arrival_s: None,
        evaluations: r.evaluations,
        control_points: r.control_points_cells.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::open_scenario;

    #[test]
    fn flying_in_a_uniform_current_takes_the_section_4_time() {
        // A straight 59 x 79 cell line, 5 m/s, 1 m/s along: l / 6 exactly.
        let mut s = open_scenario(4);
        let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
        s.current.background_mps = d;
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=10)
            .map(|i| {
                let f = i as f64 / 10.0;
                [1.0 + 59.0 * f, 1.0 + 79.0 * f]
            })
            .collect();
        let leg = fly(&ctx, &pts, None, 0.0, f64::INFINITY);
        assert_eq!(leg.outcome, Outcome::Arrived);
        let want = s.straight_distance_m() / 6.0;
        let got = leg.track.last().unwrap()[2];
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // Paused half way in time: half way along.
        let leg = fly(&ctx, &pts, None, 0.0, want / 2.0);
        let Outcome::Paused { at, next, .. } = leg.outcome else {
            panic!("{:?}", leg.outcome)
        };
        assert!(
            (at[0] - 30.5).abs() < 1e-9 && (at[1] - 40.5).abs() < 1e-9,
            "{at:?}"
        );
        assert!(next == 5 || next == 6, "{next}");
    }

    #[test]
    fn a_truth_obstacle_on_the_line_is_a_collision_at_its_time() {
        let mut s = open_scenario(4);
        // Reached at l/2 / 5 m/s; the obstacle arrives there at that time from 20 cells east.
        let t_mid = 0.5 * s.straight_distance_m() / 5.0;
        s.obstacles.push(Obstacle {
            center: [30.5 + 20.0, 40.5],
            sigma: 1.0,
            growth_mps: 0.0,
            velocity_mps: [-20.0 * 1000.0 / t_mid, 0.0],
            depth_m: None,
        });
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=100)
            .map(|i| {
                let f = i as f64 / 100.0;
                [1.0 + 59.0 * f, 1.0 + 79.0 * f]
            })
            .collect();
        let leg = fly(&ctx, &pts, None, 0.0, f64::INFINITY);
        assert_eq!(
            leg.outcome,
            Outcome::Failed {
                reason: Failure::Collision
            }
        );
        let t_hit = leg.track.last().unwrap()[2];
        assert!((t_hit - t_mid).abs() < 0.05 * t_mid, "{t_hit} vs {t_mid}");
        // Observed at t_mid / 2: the obstacle is half way, moving, sigma from the truth.
        let o = observe(&s, &s, (t_mid / 2.0, None), [10.0, 10.0], None);
        assert!((o.obstacles[0].center[0] - 40.5).abs() < 1e-9);
        assert_eq!(o.obstacles[0].velocity_mps, s.obstacles[0].velocity_mps);
        assert_eq!(o.start, [10.0, 10.0]);
    }

    /// A 3-D scenario: S (10, 10) at 100 m, D (60, 10) at 100 m, 1000 m cells, V = 2 m/s,
    /// floor 500 m; `extra` TOML appended.
    fn deep(extra: &str) -> Scenario {
        let text = format!(
            "name = \"deep\"\n[domain]\nwidth = 100.0\nheight = 40.0\ndepth_m = 500.0\n\
             [vehicle]\nspeed_mps = 2.0\n[mission]\nstart = [10.0, 10.0]\ngoal = [60.0, 10.0]\n\
             start_depth_m = 100.0\ngoal_depth_m = 100.0\n[path]\ncontrol_points = 4\nknots = 100\n{extra}"
        );
        Scenario::from_toml(&text, std::path::Path::new("deep.toml")).unwrap()
    }

    #[test]
    fn flying_in_3d_takes_the_section_19_times() {
        // A current of 1 m/s along the route at the surface, decaying with H = 100 m: at
        // 100 m it is e^-1 m/s, so the level line takes 50 km / (2 + e^-1).
        let s = deep("[current]\nbackground_mps = [1.0, 0.0]\ndecay_depth_m = 100.0\n");
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=10).map(|i| [10.0 + 5.0 * i as f64, 10.0]).collect();
        let level = vec![100.0; 11];
        let leg = fly(&ctx, &pts, Some(&level), 0.0, f64::INFINITY);
        assert_eq!(leg.outcome, Outcome::Arrived);
        let want = 50_000.0 / (2.0 + (-1.0f64).exp());
        let got = leg.track.last().unwrap()[2];
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        assert_eq!(leg.depths, level);
        // Paused half way in time: half way along, at the line's depth.
        let leg = fly(&ctx, &pts, Some(&level), 0.0, want / 2.0);
        let Outcome::Paused { at, at_depth_m, .. } = leg.outcome else {
            panic!("{:?}", leg.outcome)
        };
        assert!(
            (at[0] - 35.0).abs() < 1e-9 && at_depth_m == 100.0,
            "{at:?} {at_depth_m}"
        );
        // A dive from 100 m to 400 m over 5 km in still water: sqrt(5000^2 + 300^2) / 2 for
        // the first piece (3.4 deg, within the 30 deg limit), then level.
        let s = deep("");
        let ctx = Context::new(&s);
        let mut dive = vec![400.0; 11];
        dive[0] = 100.0;
        let leg = fly(&ctx, &pts, Some(&dive), 0.0, f64::INFINITY);
        assert_eq!(leg.outcome, Outcome::Arrived);
        let want = (5000f64.hypot(300.0) + 45_000.0) / 2.0;
        let got = leg.track.last().unwrap()[2];
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
        // 400 m down over 500 m is 39 deg: too steep, at the first piece.
        let mut steep = vec![100.0; 11];
        steep[1] = 500.0;
        let pts2: Vec<[f64; 2]> = (0..=10).map(|i| [10.0 + 0.5 * i as f64, 10.0]).collect();
        let leg = fly(&ctx, &pts2, Some(&steep), 0.0, f64::INFINITY);
        assert_eq!(
            leg.outcome,
            Outcome::Failed {
                reason: Failure::TooSteep
            }
        );
        // Below the floor: out of the domain.
        let mut low = vec![100.0; 11];
        low[3] = 600.0;
        let leg = fly(&ctx, &pts, Some(&low), 0.0, f64::INFINITY);
        assert_eq!(
            leg.outcome,
            Outcome::Failed {
                reason: Failure::OutOfDomain
            }
        );
    }

    #[test]
    fn a_3d_flight_meets_an_obstacle_only_between_its_depths() {
        let s = deep("[[obstacles]]\ncenter = [35.0, 10.0]\nsigma = 1.0\ndepth_m = [0.0, 200.0]\n");
        let ctx = Context::new(&s);
        let pts: Vec<[f64; 2]> = (0..=10).map(|i| [10.0 + 5.0 * i as f64, 10.0]).collect();
        let shallow = fly(&ctx, &pts, Some(&[100.0; 11]), 0.0, f64::INFINITY);
        assert_eq!(
            shallow.outcome,
            Outcome::Failed {
                reason: Failure::Collision
            }
        );
        assert_eq!(shallow.track.last().unwrap()[0], 35.0);
        let mut under = vec![300.0; 11];
        (under[0], under[10]) = (100.0, 100.0);
        let deep_leg = fly(&ctx, &pts, Some(&under), 0.0, f64::INFINITY);
        assert_eq!(deep_leg.outcome, Outcome::Arrived);
        // Observed mid-way, a re-plan starts where the vehicle is, at its depth.
        let o = observe(&s, &s, (1000.0, None), [20.0, 10.0], Some(250.0));
        assert_eq!((o.start, o.depth.unwrap().start_m), ([20.0, 10.0], 250.0));
        assert_eq!(o.obstacles[0].depth_m, Some([0.0, 200.0]));
    }

    #[test]
    fn a_replan_sees_the_battery_less_what_the_flight_spent() {
        use crate::model::endurance::Power;
        let mut s = open_scenario(4);
        s.endurance.power = Some(Power::new(20.0, 100.0, s.speed_mps));
        s.endurance.battery_wh = Some(1000.0);
        s.endurance.deadline_s = Some(50_000.0);
        // At one speed: t of power (120 W for 3,000 s, 100 Wh).
        let one = observe(&s, &s, (3000.0, None), [20.0, 10.0], None);
        assert!((one.endurance.battery_wh.unwrap() - 900.0).abs() < 1e-9);
        // At several: what the flight summed.
        let several = observe(&s, &s, (3000.0, Some(42.0)), [20.0, 10.0], None);
        assert_eq!(several.endurance.battery_wh, Some(958.0));
        assert_eq!(several.endurance.deadline_s, Some(47_000.0));
    }
}
