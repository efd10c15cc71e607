//! `asdplan mission`: flags into `asdplan::planning::mission::run`, then `mission.json`, the figure
//! and the summary.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use clap::Args;

use asdplan::Evaluation;
use asdplan::Scenario;
use asdplan::evaluation::cpu::PathTrace;
use asdplan::output::hms;
use asdplan::output::plot::{PlotPath, plan_svg_with_references};
use asdplan::output::{self, Artifact, json_text};
use asdplan::planning::mission::{self, Flight, MissionError, MissionOptions, MissionResult};

use super::plan::{PlanArgs, flag_error};
use super::settings::load;
use super::{NoFeasiblePath, Progress, emit, make_evaluator};

#[derive(Args, Debug)]
pub struct MissionArgs {
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The truth the mission is flown in (TOML): the forecast's domain, vehicle, mission
    /// and obstacles, with its own current and obstacle motion (MODEL.md §16).
    #[arg(
        long,
        required_unless_present = "truth_member",
        conflicts_with = "truth_member"
    )]
    pub truth: Option<PathBuf>,
    /// On an ensemble forecast (MODEL.md §20): fly in its member K (counted from 0), the
    /// plan made on the whole ensemble, or with --hold-out on the other members.
    #[arg(long, value_name = "K")]
    pub truth_member: Option<usize>,
    /// With --truth-member: plan on the ensemble without that member.
    #[arg(long, requires = "truth_member")]
    pub hold_out: bool,
    /// Re-plan every this many seconds of mission time; without it the plan is flown once.
    #[arg(long, value_name = "SECONDS")]
    pub replan_every: Option<f64>,
    /// At every re-plan also plan from scratch at the same budget and record its predicted
    /// arrival beside the warm start's (twice the planning time; the warm plan is flown).
    #[arg(long)]
    pub also_cold: bool,
}

pub fn run(a: MissionArgs) -> Result<()> {
    let started = Instant::now();
    if a.plan.algo.as_deref() == Some("graph") {
        bail!("--algo graph: a mission plans with an optimizer (ga, qpso or cmaes)");
    }
    if a.plan.objective == Some(super::plan::ObjectiveArg::Pareto) {
        bail!("--objective pareto: a mission flies one plan and re-plans it; use time or energy");
    }
    let (forecast, truth) = pair(&a)?;
    let options = MissionOptions {
        plan: a.plan.options(&forecast)?,
        replan_every_s: a.replan_every,
        also_cold: a.also_cold,
    };
    let mut ev = make_evaluator(a.plan.run.backend(), &forecast)?;
    let mut observer = Progress::new(a.plan.run.quiet);
    let file = mission::run_with(&forecast, &truth, &options, ev.as_mut(), &mut observer)
        .map_err(mission_error)?;
    let text = json_text(&file);
    let artifacts = mission_figures(&file, &forecast, &truth, &text);
    let written = a
        .plan
        .run
        .out
        .as_deref()
        .map(|dir| output::write_listed(dir, &asdplan::output::plot::with_pngs(artifacts)))
        .transpose()?;
    if a.plan.json {
        return emit(None, &text);
    }
    let mut s = mission_text(&file, &forecast, &truth, a.replan_every);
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
            file.flown.failure.map_or("?", |r| r.as_str())
        ))
        .into());
    }
    Ok(())
}

/// The forecast and the truth: the files given, or an ensemble forecast and its member
/// `--truth-member` (the forecast then without it where `--hold-out`).
fn pair(a: &MissionArgs) -> Result<(Scenario, Scenario)> {
    let path = &a.plan.scenario;
    let (Some(k), None) = (a.truth_member, &a.truth) else {
        let truth = a.truth.as_ref().map(|t| load(t)).transpose()?;
        let forecast = load(path)?;
        return truth.map(|t| (forecast, t)).ok_or_else(|| {
            anyhow::anyhow!("--truth or --truth-member: the mission needs a truth")
        });
    };
    let ensemble = super::settings::load_any(path)?;
    let count = ensemble.current.members.as_ref().map_or(0, |m| m.len());
    if count == 0 {
        bail!(
            "--truth-member {k}: {} is not an ensemble (current.grid.members or a member \
             dimension, MODEL.md §20)",
            path.display()
        );
    }
    let Some(mut truth) = asdplan::evaluation::ensemble::member(&ensemble, k) else {
        bail!(
            "--truth-member {k}: the ensemble has members 0..{}",
            count - 1
        );
    };
    truth.name = format!("{} (member {k})", ensemble.name);
    let forecast = if a.hold_out {
        let Some(mut rest) = asdplan::evaluation::ensemble::without_member(&ensemble, k) else {
            bail!("--hold-out: the ensemble has one member; the plan needs another");
        };
        rest.name = format!("{} (without member {k})", ensemble.name);
        rest
    } else {
        ensemble
    };
    Ok((forecast, truth))
}

/// A mission error as the CLI reports it: an infeasible first plan is exit 3, an option
/// names its flag.
fn mission_error(e: MissionError) -> anyhow::Error {
    match e {
        e @ MissionError::FirstPlanInfeasible(_) => NoFeasiblePath(e.to_string()).into(),
        MissionError::Plan(e) => flag_error(e),
        MissionError::Option {
            option,
            expected,
            got,
        } => {
            let flag = match option {
                "replan_every_s" => "--replan-every",
                other => other,
            };
            anyhow::anyhow!("{flag}: expected {expected}, got {got}")
        }
        e => e.into(),
    }
}

/// `mission.json` (`text`), the map of the tracks and plans (`mission.svg`) and, in 3-D,
/// the executed track's depth section.
fn mission_figures(
    file: &MissionResult,
    forecast: &Scenario,
    truth: &Scenario,
    text: &str,
) -> Vec<Artifact> {
    let as_trace = |f: &Flight, label: &str| PlotPath {
        label: label.to_string(),
        trace: PathTrace {
            points: f.track.iter().map(|p| [p[0], p[1]]).collect(),
            depths_m: f.track_depths_m.clone(),
            times_s: Some(f.track.iter().map(|p| p[2]).collect()),
            speeds_mps: None,
            evaluation: Evaluation {
                cost_s: f.executed_time_s.unwrap_or(f64::INFINITY),
                travel_time_s: f.track.last().map(|p| p[2]),
                failure: f.failure,
                energy_wh: None,
            },
        },
    };
    let tracks = [
        as_trace(&file.flown, &flight_label("executed", &file.flown)),
        as_trace(&file.once, &flight_label("plan once", &file.once)),
    ];
    // The first plan carries the legend's key for all of them.
    let key = match (file.plan_traces.first(), file.plan_traces.last()) {
        (Some((first, _)), Some((last, _))) => format!(
            "the {} plans, dashed, coloured by when each was made: teal the first ({}) to \
             magenta the last ({}); a dot where each began",
            file.plan_traces.len(),
            hms(*first),
            hms(*last)
        ),
        _ => "plans".into(),
    };
    let grey: Vec<PlotPath> = (file.plan_traces.iter().enumerate())
        .map(|(i, (t, trace))| PlotPath {
            label: if i == 0 {
                key.clone()
            } else {
                format!("plan at {}", hms(*t))
            },
            trace: trace.clone(),
        })
        .collect();
    let refs: Vec<&PlotPath> = grey.iter().collect();
    // Titled by the mission; the map is the truth's (where the ship really was).
    let mut shown = truth.clone();
    shown.name = format!("mission {} in the truth {}", forecast.name, truth.name);
    let svg = plan_svg_with_references(&shown, &tracks, &refs, Some(&key));
    let mut artifacts = vec![
        Artifact::new("mission.json", text.to_owned()),
        Artifact::new("mission.svg", svg),
    ];
    // A 3-D mission's executed track against depth, the truth's floor and obstacles.
    if truth.depth.is_some() {
        let label = format!(
            "executed track, mission {} in the truth {}",
            forecast.name, truth.name
        );
        let section = asdplan::output::plot::depth_section_svg(truth, &tracks[0].trace, &label);
        artifacts.push(Artifact::new("depth.svg", section));
    }
    artifacts
}

/// The summary's lines: open water, the plan flown once, the re-planned flight.
fn mission_text(
    file: &MissionResult,
    forecast: &Scenario,
    truth: &Scenario,
    replan_every: Option<f64>,
) -> String {
    let mut s = String::new();
    let line = |f: &Flight| match (f.executed_time_s, f.failure) {
        (Some(t), _) => format!("arrived in {t:.1} s ({})", hms(t)),
        (None, r) => format!(
            "failed ({}) at {}",
            r.map_or("?", |r| r.as_str()),
            hms(f.track.last().map_or(0.0, |p| p[2]))
        ),
    };
    s += &format!(
        "mission {} in the truth {}: open water {:.1} s\n",
        forecast.name, truth.name, file.open_water_time_s
    );
    s += &format!("plan once: {}\n", line(&file.once));
    match replan_every {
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
    s
}

fn flight_label(what: &str, f: &Flight) -> String {
    match (f.executed_time_s, f.failure) {
        (Some(t), _) => format!("{what} ({})", hms(t)),
        (None, r) => format!("{what} (failed: {})", r.map_or("?", |r| r.as_str())),
    }
}
