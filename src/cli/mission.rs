//! `asdplan mission`: plan on the forecast, fly in the truth, re-plan every `dt` seconds from
//! the vehicle's truth position with the obstacles observed then (MODEL.md §16), and fly the
//! "plan once" path beside it for comparison.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use clap::Args;
use serde::Serialize;

use asdplan::cpu::{Context, PathTrace};
use asdplan::graph::fit::fit_spline;
use asdplan::mission::{Leg, Outcome, check_pair, fly, observe};
use asdplan::output::{self, Artifact, json_text};
use asdplan::plot::{PlotPath, plan_svg_with_references};
use asdplan::report::{ScenarioId, hms};
use asdplan::{Evaluation, Scenario};

use super::plan::{PlanArgs, Solved, solve};
use super::settings::load;
use super::{NoFeasiblePath, emit, make_evaluator};

#[derive(Args, Debug)]
pub struct MissionArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The truth the mission is flown in (TOML): the forecast's domain, vehicle, mission
    /// and obstacles, with its own current and obstacle motion (MODEL.md §16).
    #[arg(long)]
    pub truth: PathBuf,
    /// Re-plan every this many seconds of mission time; without it the plan is flown once.
    #[arg(long, value_name = "SECONDS")]
    pub replan_every: Option<f64>,
    /// Plan around every observed obstacle with this much room to spare, metres (MODEL.md
    /// §16 says 0: the planner may then pass a disc at its very edge, where rounding decides
    /// whether the truth sees a collision; a few metres make the re-planned path robust).
    #[arg(long, default_value_t = 0.0, value_name = "METRES")]
    pub clearance: f64,
    /// At every re-plan also plan from scratch at the same budget and record its predicted
    /// arrival beside the warm start's (twice the planning time; the warm plan is flown).
    #[arg(long)]
    pub also_cold: bool,
}

/// One plan the mission made.
#[derive(Debug, Serialize)]
struct PlanEntry {
    /// Mission time the plan was made at, s.
    epoch_s: f64,
    /// Where the vehicle was (cells).
    start: [f64; 2],
    /// The plan's own travel time from `start`, s, and the arrival it predicts.
    predicted_time_s: Option<f64>,
    predicted_arrival_s: Option<f64>,
    feasible: bool,
    /// Whether it was flown (an infeasible re-plan leaves the previous plan in force).
    adopted: bool,
    /// Whether the rest of the previous plan was among its first guesses.
    warm_start: bool,
    /// With `--also-cold`: the predicted arrival of a plan from scratch at the same budget.
    #[serde(skip_serializing_if = "Option::is_none")]
    cold_predicted_arrival_s: Option<Option<f64>>,
    evaluations: u64,
    control_points: Vec<[f64; 2]>,
}

#[derive(Debug, Serialize)]
struct Flight {
    succeeded: bool,
    failure: Option<&'static str>,
    /// The truth arrival time at D, s; `None` when the mission failed.
    executed_time_s: Option<f64>,
    /// `[x_cells, y_cells, t_s]` from S, with the truth arrival times.
    track: Vec<[f64; 3]>,
}

impl Flight {
    fn new(track: Vec<[f64; 3]>, outcome: Outcome) -> Flight {
        let failure = match outcome {
            Outcome::Failed { reason } => Some(reason.as_str()),
            _ => None,
        };
        let succeeded = outcome == Outcome::Arrived;
        Flight {
            succeeded,
            failure,
            executed_time_s: succeeded.then(|| track.last().map_or(0.0, |p| p[2])),
            track,
        }
    }
}

#[derive(Debug, Serialize)]
struct MissionFile {
    forecast: ScenarioId,
    truth: ScenarioId,
    replan_every_s: Option<f64>,
    /// `l / V`: the straight line in still water.
    open_water_time_s: f64,
    #[serde(flatten)]
    flown: Flight,
    plans: Vec<PlanEntry>,
    once: Flight,
    wall_s: f64,
}

fn pairs(cps: &[f64]) -> Vec<[f64; 2]> {
    cps.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

/// Plans on `scenario`; the trace of its best path (from the scenario's start).
fn plan_on(
    a: &MissionArgs,
    scenario: &Scenario,
    warm: Vec<Vec<f64>>,
) -> Result<(Solved, PathTrace)> {
    let mut ev = make_evaluator(a.plan.run.backend(), scenario)?;
    let solved = solve(&a.plan, scenario, ev.as_mut(), warm, true)?;
    let trace = asdplan::report::trace_best(scenario, &solved.result);
    Ok((solved, trace))
}

fn entry(epoch: f64, start: [f64; 2], solved: &Solved, adopted: bool, warm: bool) -> PlanEntry {
    let best: Evaluation = solved.result.best;
    let t = best.feasible().then_some(best.cost_s);
    PlanEntry {
        epoch_s: epoch,
        start,
        predicted_time_s: t,
        predicted_arrival_s: t.map(|t| epoch + t),
        feasible: best.feasible(),
        adopted,
        warm_start: warm,
        cold_predicted_arrival_s: None,
        evaluations: solved.result.evaluations,
        control_points: pairs(&solved.result.best_points),
    }
}

pub fn run(a: MissionArgs) -> Result<()> {
    let started = Instant::now();
    if a.plan.algo.as_deref() == Some("graph") {
        bail!("--algo graph: a mission plans with an optimizer (ga, qpso or cmaes)");
    }
    if let Some(dt) = a.replan_every
        && !(dt.is_finite() && dt > 0.0)
    {
        bail!("--replan-every: expected a positive number of seconds, got {dt}");
    }
    if !(a.clearance.is_finite() && a.clearance >= 0.0) {
        bail!("--clearance: expected metres >= 0, got {}", a.clearance);
    }
    let forecast = load(&a.plan.scenario)?;
    let truth = load(&a.truth)?;
    check_pair(&forecast, &truth).with_context(|| a.truth.display().to_string())?;
    let truth_ctx = Context::new(&truth);

    // The first plan, on the forecast; flown once as it is, and the start of the mission.
    let (first, first_trace) = plan_on(&a, &forecast, Vec::new())?;
    if !first.result.best.feasible() {
        return Err(NoFeasiblePath(format!(
            "the first plan, on the forecast, fails by {}; nothing was flown or written",
            first
                .result
                .best
                .failure
                .map_or("unevaluated", |f| f.as_str())
        ))
        .into());
    }
    let once_leg = fly(&truth_ctx, &first_trace.points.clone(), 0.0, f64::INFINITY);
    let once = Flight::new(once_leg.track, once_leg.outcome);

    let mut plans = vec![entry(0.0, forecast.start, &first, true, false)];
    let mut grey = vec![PlotPath {
        label: "plans (grey)".into(),
        trace: first_trace.clone(),
    }];
    let mut route = first_trace.points.clone();
    let mut track: Vec<[f64; 3]> = Vec::new();
    let mut t = 0.0;
    // A bound on the epochs, so that a tiny --replan-every cannot run for ever: the mission
    // may last at most 20 times the plan-once time, or 1000 epochs.
    let horizon = 20.0 * first.result.best.cost_s.max(1.0);
    let outcome = loop {
        let until = match a.replan_every {
            Some(dt) if t + dt < horizon && plans.len() < 1000 => t + dt,
            _ => f64::INFINITY,
        };
        let Leg {
            track: leg,
            outcome,
        } = fly(&truth_ctx, &route, t, until);
        if track.is_empty() {
            track.extend(leg);
        } else {
            track.extend(leg.into_iter().skip(1));
        }
        let Outcome::Paused { at, next } = outcome else {
            break outcome;
        };
        t = until;
        let mut rest = vec![at];
        rest.extend_from_slice(&route[next..]);
        let remaining: f64 = rest
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        if remaining < 1e-3 {
            route = rest;
            continue;
        }
        let clearance = a.clearance / forecast.domain.cell_size_m;
        let seen = observe(&forecast, &truth, t, at, clearance);
        let warm = fit_spline(&Context::new(&seen), &rest);
        let (solved, trace) = plan_on(&a, &seen, vec![warm])?;
        let adopt = solved.result.best.feasible();
        let mut e = entry(t, at, &solved, adopt, true);
        if a.also_cold {
            let (cold, _) = plan_on(&a, &seen, Vec::new())?;
            let b = cold.result.best;
            e.cold_predicted_arrival_s = Some(b.feasible().then_some(t + b.cost_s));
        }
        plans.push(e);
        if adopt {
            route = trace.points.clone();
            grey.push(PlotPath {
                label: format!("plan at {}", hms(t)),
                trace,
            });
        } else {
            route = rest;
        }
    };
    let flown = Flight::new(track, outcome);

    let file = MissionFile {
        forecast: ScenarioId::of_file(&forecast, &a.plan.scenario),
        truth: ScenarioId::of_file(&truth, &a.truth),
        replan_every_s: a.replan_every,
        open_water_time_s: forecast.straight_distance_m() / forecast.speed_mps,
        flown,
        plans,
        once,
        wall_s: started.elapsed().as_secs_f64(),
    };
    let text = json_text(&file);
    let as_trace = |f: &Flight, label: &str| PlotPath {
        label: label.to_string(),
        trace: PathTrace {
            points: f.track.iter().map(|p| [p[0], p[1]]).collect(),
            times_s: Some(f.track.iter().map(|p| p[2]).collect()),
            evaluation: Evaluation {
                cost_s: f.executed_time_s.unwrap_or(f64::INFINITY),
                travel_time_s: f.track.last().map(|p| p[2]),
                failure: None,
            },
        },
    };
    let tracks = [
        as_trace(&file.flown, &flight_label("executed", &file.flown)),
        as_trace(&file.once, &flight_label("plan once", &file.once)),
    ];
    let refs: Vec<&PlotPath> = grey.iter().collect();
    let svg = plan_svg_with_references(&truth, &tracks, &refs, Some("plans (grey)"));
    let written = a
        .plan
        .run
        .out
        .as_deref()
        .map(|dir| {
            output::write_listed(
                dir,
                &asdplan::plot::with_pngs(vec![
                    Artifact::new("mission.json", text.clone()),
                    Artifact::new("mission.svg", svg),
                ]),
            )
        })
        .transpose()?;
    if a.plan.json {
        return emit(None, &text);
    }
    let mut s = String::new();
    let line = |f: &Flight| match (f.executed_time_s, f.failure) {
        (Some(t), _) => format!("arrived in {t:.1} s ({})", hms(t)),
        (None, r) => format!(
            "failed ({}) at {}",
            r.unwrap_or("?"),
            hms(f.track.last().map_or(0.0, |p| p[2]))
        ),
    };
    s += &format!(
        "mission {} in the truth {}: open water {:.1} s\n",
        forecast.name, truth.name, file.open_water_time_s
    );
    s += &format!("plan once: {}\n", line(&file.once));
    match a.replan_every {
        Some(dt) => {
            s += &format!(
                "re-planned every {dt} s ({} plans, {} adopted): {}\n",
                file.plans.len(),
                file.plans.iter().filter(|p| p.adopted).count(),
                line(&file.flown)
            );
            if let Some(t) = file.flown.executed_time_s {
                s += &format!(
                    "  {:+.2} % over open water\n",
                    100.0 * (t / file.open_water_time_s - 1.0)
                );
            }
        }
        None => s += "no re-planning (--replan-every not given)\n",
    }
    if let Some(w) = written {
        s += &format!("wrote {w}\n");
    }
    s += &format!(
        "command: {:.2} s wall in all\n",
        started.elapsed().as_secs_f64()
    );
    emit(None, &s)?;
    if !file.flown.succeeded {
        return Err(NoFeasiblePath(format!(
            "the mission failed in the truth: {}",
            file.flown.failure.unwrap_or("?")
        ))
        .into());
    }
    Ok(())
}

fn flight_label(what: &str, f: &Flight) -> String {
    match (f.executed_time_s, f.failure) {
        (Some(t), _) => format!("{what} ({})", hms(t)),
        (None, r) => format!("{what} (failed: {})", r.unwrap_or("?")),
    }
}
