//! The library is what the CLI runs: `asdplan::plan` and `asdplan::mission::run`, called with
//! no binary, give what `asdplan plan` and `asdplan mission` write, bit for bit (wall times
//! aside), and what they write reads back as the same types; progress and warnings reach an
//! observer, and a mission makes all its plans on one evaluator.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::Command;

use asdplan::evaluation::backend::Backend;
use asdplan::mission::{self, MissionOptions, MissionResult};
use asdplan::planning::{Observer, SearchOptions, Silent, plan_with};
use asdplan::{CpuEvaluator, Evaluation, Evaluator, PlanOptions, PlanResult, Scenario};
use serde_json::Value;

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// The CLI's JSON (its text and its value) for `args` on the CPU backend; it must succeed.
fn cli_json(args: &[&str]) -> (String, Value) {
    let o = Command::new(env!("CARGO_BIN_EXE_asdplan"))
        .args(args)
        .args(["--backend", "cpu", "--json"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let value = serde_json::from_str(&text).unwrap();
    (text, value)
}

/// `lib` serialised is `cli`, wall times aside.
fn assert_same(lib: &impl serde::Serialize, cli: &Value) {
    let lib = serde_json::to_value(lib).unwrap();
    assert_eq!(without_wall_times(lib), without_wall_times(cli.clone()));
}

/// `v` with every `wall_s` (seconds measured, never the same twice) set to 0.
fn without_wall_times(mut v: Value) -> Value {
    fn walk(v: &mut Value) {
        match v {
            Value::Object(map) => {
                for (k, x) in map.iter_mut() {
                    if k == "wall_s" {
                        *x = Value::from(0.0);
                    } else {
                        walk(x);
                    }
                }
            }
            Value::Array(xs) => xs.iter_mut().for_each(walk),
            _ => {}
        }
    }
    walk(&mut v);
    v
}

fn small(budget: u64) -> PlanOptions {
    PlanOptions {
        search: SearchOptions {
            budget: Some(budget),
            ..SearchOptions::default()
        },
        backend: Backend::Cpu,
        ..PlanOptions::default()
    }
}

#[test]
fn plan_in_the_library_is_what_the_cli_writes() {
    let path = scenario_path("paper-fixed");
    let scenario = Scenario::load(&path).unwrap();
    let lib = asdplan::plan(&scenario, &small(4000)).unwrap();
    assert!(lib.feasible, "{:?}", lib.reason);
    let gap = lib
        .gap
        .as_ref()
        .expect("the default options run the baseline");
    assert!(
        gap.reference == "graph"
            && gap.refined_time_s == Some(gap.reference_time_s)
            && gap.reference_time_s > 0.0
            && gap.total_pct.is_some(),
        "{gap:?}"
    );

    let (text, cli) = cli_json(&["plan", path.to_str().unwrap(), "--budget", "4000"]);
    assert_same(&lib, &cli);
    // What the CLI wrote is a PlanResult again, field for field.
    let back: PlanResult = serde_json::from_str(&text).unwrap();
    assert!(back.detail.is_none());
    assert_eq!(serde_json::to_value(&back).unwrap(), cli);
}

#[test]
fn the_paper_preset_in_the_library_is_the_cli_run() {
    let path = scenario_path("paper-fixed");
    let scenario = Scenario::load(&path).unwrap();
    let options = PlanOptions {
        preset: asdplan::planning::Preset::Paper,
        population: Some(20),
        iterations: Some(5),
        baseline: None,
        backend: Backend::Cpu,
        seed: 3,
        ..PlanOptions::default()
    };
    let lib = asdplan::plan(&scenario, &options).unwrap();
    let detail = lib.detail.as_ref().unwrap();
    assert!(detail.choice.search.is_none(), "the paper's single run");
    assert_eq!(lib.settings.algorithm, "ga");
    assert_eq!(lib.settings.scheme, "asd");
    assert_eq!(lib.history.len(), 6);
    let (_, cli) = cli_json(&[
        "plan",
        path.to_str().unwrap(),
        "--preset",
        "paper",
        "--pop",
        "20",
        "--iters",
        "5",
        "--seed",
        "3",
        "--no-baseline",
    ]);
    assert_same(&lib, &cli);
}

/// The bundled ship pair and a quick mission on it: 3,000 evaluations a plan, no baseline,
/// 10 m of clearance, re-planned every `dt` seconds.
fn ship_mission(dt: f64, also_cold: bool) -> (Scenario, Scenario, MissionOptions) {
    let load = |name| Scenario::load(&scenario_path(name)).unwrap();
    let options = MissionOptions {
        plan: PlanOptions {
            baseline: None,
            clearance_m: Some(10.0),
            ..small(3000)
        },
        replan_every_s: Some(dt),
        also_cold,
    };
    (load("ship-forecast"), load("ship-truth"), options)
}

#[test]
fn a_mission_in_the_library_is_what_the_cli_writes() {
    let (f, t) = (scenario_path("ship-forecast"), scenario_path("ship-truth"));
    let (forecast, truth, options) = ship_mission(1800.0, false);
    let lib = mission::run(&forecast, &truth, &options).unwrap();
    assert!(lib.plans.len() >= 2, "it re-planned: {:?}", lib.plans.len());
    assert!(lib.plans.iter().skip(1).all(|p| p.warm_start));
    assert_eq!(
        lib.plan_traces.len(),
        lib.plans.iter().filter(|p| p.adopted).count()
    );

    let (text, cli) = cli_json(&[
        "mission",
        f.to_str().unwrap(),
        "--truth",
        t.to_str().unwrap(),
        "--replan-every",
        "1800",
        "--clearance",
        "10",
        "--no-baseline",
        "--budget",
        "3000",
    ]);
    assert_same(&lib, &cli);
    let back: MissionResult = serde_json::from_str(&text).unwrap();
    assert_eq!(serde_json::to_value(&back).unwrap(), cli);
}

#[test]
fn the_library_reports_bad_options_by_name_and_prints_nothing() {
    let scenario = Scenario::load(&scenario_path("paper-fixed")).unwrap();
    let bad = PlanOptions {
        population: Some(1),
        baseline: None,
        backend: Backend::Cpu,
        ..PlanOptions::default()
    };
    let e = asdplan::plan(&scenario, &bad).unwrap_err().to_string();
    assert!(e.starts_with("pop: expected at least 2"), "{e}");

    let no_baseline = PlanOptions {
        baseline: None,
        search: SearchOptions {
            init: Some(asdplan::planning::Init::Baseline),
            ..SearchOptions::default()
        },
        ..PlanOptions::default()
    };
    let e = asdplan::plan(&scenario, &no_baseline)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs the graph baseline"), "{e}");

    let truth = scenario.clone();
    let options = MissionOptions {
        replan_every_s: Some(-1.0),
        ..MissionOptions::default()
    };
    let e = mission::run(&scenario, &truth, &options)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "replan_every_s: expected a positive number of seconds, got -1"
    );
}

/// What an observer heard, in order.
#[derive(Default)]
struct Recorder {
    events: Vec<String>,
    positions: Vec<u64>,
}

impl Observer for Recorder {
    fn stage(&mut self, what: &str) {
        self.events.push(format!("stage {what}"));
    }
    fn start(&mut self, steps: u64, unit: &str) {
        self.events.push(format!("start {steps} {unit}"));
    }
    fn progress(&mut self, position: u64, _best_cost_s: f64) -> ControlFlow<()> {
        self.positions.push(position);
        ControlFlow::Continue(())
    }
    fn finish(&mut self) {
        self.events.push("finish".into());
    }
    fn warning(&mut self, message: &str) {
        self.events.push(format!("warning {message}"));
    }
}

#[test]
fn progress_and_warnings_go_to_the_observer() {
    let scenario = Scenario::load(&scenario_path("paper-fixed")).unwrap();
    let mut ev = CpuEvaluator::new(&scenario);
    let mut heard = Recorder::default();
    let r = plan_with(&scenario, &small(4000), &mut ev, &mut heard).unwrap();
    assert_eq!(
        heard.events,
        ["stage graph baseline", "start 4000 evaluations", "finish"]
    );
    assert!(heard.positions.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(heard.positions.last().copied(), Some(r.evaluations));

    // A baseline that cannot be had is a warning, and the plan goes on without a gap.
    let mut walled = scenario.clone();
    walled.obstacles.push(asdplan::model::scenario::Obstacle {
        center: walled.goal,
        sigma: 0.2,
        growth_mps: 0.0,
        velocity_mps: [0.0, 0.0],
        depth_m: None,
    });
    let mut heard = Recorder::default();
    let r = plan_with(&walled, &small(4000), &mut ev, &mut heard).unwrap();
    assert!(r.gap.is_none());
    let warned: Vec<&String> = heard
        .events
        .iter()
        .filter(|e| e.starts_with("warning"))
        .collect();
    assert_eq!(warned.len(), 1, "{:?}", heard.events);
    assert!(warned[0].contains("no gap is reported"), "{warned:?}");
}

/// The CPU evaluator, counting what a mission asks of it.
struct Counting {
    inner: CpuEvaluator,
    scenarios: usize,
    paths: u64,
}

impl Evaluator for Counting {
    fn describe(&self) -> String {
        self.inner.describe()
    }
    fn backend(&self) -> &'static str {
        "cpu"
    }
    fn control_points(&self) -> usize {
        self.inner.control_points()
    }
    fn set_scenario(&mut self, s: &Scenario) -> Result<(), asdplan::EvalError> {
        self.scenarios += 1;
        self.inner.set_scenario(s)
    }
    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), asdplan::EvalError> {
        self.paths += out.len() as u64;
        self.inner.evaluate(cps, out)
    }
}

#[test]
fn a_mission_makes_every_plan_on_one_evaluator() {
    let (forecast, truth, options) = ship_mission(3600.0, true);
    let mut ev = Counting {
        inner: CpuEvaluator::new(&forecast),
        scenarios: 0,
        paths: 0,
    };
    let m = mission::run_with(&forecast, &truth, &options, &mut ev, &mut Silent).unwrap();
    // Each warm re-plan has a cold twin on the same evaluator; every plan is set its
    // scenario by the mission, then its search's (the discs wider by the clearance), then
    // the mission's back.
    let replans = m.plans.len() - 1;
    assert!(replans >= 2, "{replans}");
    assert_eq!(ev.scenarios, 3 * (1 + 2 * replans));
    let warm: u64 = m.plans.iter().map(|p| p.evaluations).sum();
    assert!(ev.paths > warm, "the cold plans are counted too");
    assert!(
        m.plans
            .iter()
            .skip(1)
            .all(|p| p.cold_predicted_arrival_s.is_some())
    );
}
