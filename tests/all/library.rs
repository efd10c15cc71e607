//! The library is what the CLI runs: `asdplan::plan` and `asdplan::planning::mission::run`, called
//! with no binary, give what `asdplan plan` and `asdplan mission` write, bit for bit (wall
//! times aside), and what they write reads back as the same types.

use std::path::PathBuf;
use std::process::Command;

use asdplan::evaluation::backend::Backend;
use asdplan::planning::SearchOptions;
use asdplan::planning::mission::{self, MissionOptions, MissionResult};
use asdplan::{PlanOptions, PlanResult, Scenario};
use serde_json::Value;

fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// The CLI's JSON for `args`, which must succeed.
fn cli_json(args: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_asdplan"))
        .args(args)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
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
        gap.refined_time_s > 0.0 && gap.total_pct.is_some(),
        "{gap:?}"
    );

    let text = cli_json(&[
        "plan",
        path.to_str().unwrap(),
        "--budget",
        "4000",
        "--backend",
        "cpu",
        "--json",
    ]);
    let cli: Value = serde_json::from_str(&text).unwrap();
    let ours = serde_json::to_value(&lib).unwrap();
    assert_eq!(without_wall_times(ours), without_wall_times(cli.clone()));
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
    let text = cli_json(&[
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
        "--backend",
        "cpu",
        "--json",
    ]);
    let cli: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        without_wall_times(serde_json::to_value(&lib).unwrap()),
        without_wall_times(cli)
    );
}

#[test]
fn a_mission_in_the_library_is_what_the_cli_writes() {
    let (f, t) = (scenario_path("ship-forecast"), scenario_path("ship-truth"));
    let forecast = Scenario::load(&f).unwrap();
    let truth = Scenario::load(&t).unwrap();
    let options = MissionOptions {
        plan: PlanOptions {
            baseline: None,
            ..small(3000)
        },
        replan_every_s: Some(1800.0),
        clearance_m: 10.0,
        also_cold: false,
    };
    let lib = mission::run(&forecast, &truth, &options).unwrap();
    assert!(lib.plans.len() >= 2, "it re-planned: {:?}", lib.plans.len());
    assert!(lib.plans.iter().skip(1).all(|p| p.warm_start));
    assert_eq!(
        lib.plan_traces.len(),
        lib.plans.iter().filter(|p| p.adopted).count()
    );

    let text = cli_json(&[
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
        "--backend",
        "cpu",
        "--json",
    ]);
    let cli: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        without_wall_times(serde_json::to_value(&lib).unwrap()),
        without_wall_times(cli.clone())
    );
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
