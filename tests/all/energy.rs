//! Energy and the mission's limits (MODEL.md §21) against closed forms: in still water a
//! straight path at speed `V` over `d` metres takes `d / V` seconds and spends
//! `(d / V) (P_h + k V^3)` joules; a deadline before that arrival makes it `late`, a battery
//! below that energy makes it `battery`; a scenario without the keys reports no energy.

use std::path::Path;

use crate::asdplan;

/// 80 km of still water (cells of 1 km, S = (10, 50), D = (90, 50)) at 1.5 m/s, with the
/// `extra` keys: `[vehicle]` lines first, then `[mission]` lines.
fn scenario(dir: &Path, vehicle: &str, mission: &str) -> std::path::PathBuf {
    let text = format!(
        "name = \"energy\"\n\
         [domain]\nwidth = 100.0\nheight = 100.0\ncell_size_m = 1000.0\n\
         [vehicle]\nspeed_mps = 1.5\n{vehicle}\n\
         [mission]\nstart = [10.0, 50.0]\ngoal = [90.0, 50.0]\n{mission}\n\
         [path]\ncontrol_points = 4\nknots = 100\n"
    );
    let p = dir.join("energy.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const POWER: &str = "[vehicle.power]\nhotel_w = 20.0\npropulsion_w = 100.0\n";

/// The straight path's control points, evenly on the line S -> D.
fn straight(dir: &Path) -> std::path::PathBuf {
    let cps: Vec<[f64; 2]> = (1..=4).map(|j| [10.0 + 16.0 * j as f64, 50.0]).collect();
    let p = dir.join("paths.json");
    std::fs::write(&p, serde_json::json!({ "paths": [cps] }).to_string()).unwrap();
    p
}

fn eval(scenario: &Path, paths: &Path, backend: &str) -> serde_json::Value {
    let o = asdplan(&[
        "eval",
        scenario.to_str().unwrap(),
        paths.to_str().unwrap(),
        "--backend",
        backend,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["results"][0].clone()
}

#[test]
fn still_water_energy_is_time_times_power() {
    let dir = tempfile::tempdir().unwrap();
    // Battery (vehicle.battery_wh) goes in [vehicle], before its [vehicle.power] table.
    let s = scenario(dir.path(), POWER, "");
    let r = eval(&s, &straight(dir.path()), "cpu");
    let t = 80_000.0 / 1.5;
    assert!(
        (r["travel_time_s"].as_f64().unwrap() - t).abs() < 1e-6,
        "{r}"
    );
    // 53,333 s at 20 + 100 W: 1,777.8 Wh.
    let wh = r["energy_wh"].as_f64().unwrap();
    assert!((wh - t * 120.0 / 3600.0).abs() < 1e-6, "{wh}");
    assert!((wh - 1777.78).abs() < 0.01, "{wh}");
    // Without [vehicle.power] there is no energy key at all (every file as before).
    let plain = dir.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    let s = scenario(&plain, "", "");
    let r = eval(&s, &straight(dir.path()), "cpu");
    assert!(r.get("energy_wh").is_none(), "{r}");
    assert_eq!(r["feasible"], true);
}

#[test]
fn a_deadline_before_the_arrival_is_late_and_a_small_battery_is_battery() {
    let dir = tempfile::tempdir().unwrap();
    let paths = straight(dir.path());
    // The arrival is 53,333 s: a deadline of 50,000 s is missed, 60,000 s is met.
    let late = scenario(dir.path(), "", "deadline_s = 50000.0");
    let r = eval(&late, &paths, "cpu");
    assert_eq!(r["reason"], "late", "{r}");
    assert_eq!(r["cost_s"], serde_json::Value::Null);
    assert!((r["travel_time_s"].as_f64().unwrap() - 80_000.0 / 1.5).abs() < 1e-6);
    let ok = scenario(dir.path(), "", "deadline_s = 60000.0");
    assert_eq!(eval(&ok, &paths, "cpu")["feasible"], true);
    // 1,777.8 Wh spent: a battery of 1,700 Wh is short, one of 1,800 Wh is enough.
    let short = scenario(dir.path(), &format!("battery_wh = 1700.0\n{POWER}"), "");
    let r = eval(&short, &paths, "cpu");
    assert_eq!(r["reason"], "battery", "{r}");
    assert!((r["energy_wh"].as_f64().unwrap() - 1777.78).abs() < 0.01);
    let enough = scenario(dir.path(), &format!("battery_wh = 1800.0\n{POWER}"), "");
    assert_eq!(eval(&enough, &paths, "cpu")["feasible"], true);
    // Late comes first where both apply.
    let both = scenario(
        dir.path(),
        &format!("battery_wh = 1700.0\n{POWER}"),
        "deadline_s = 50000.0",
    );
    assert_eq!(eval(&both, &paths, "cpu")["reason"], "late");
}

#[test]
fn a_deadline_no_path_can_meet_exits_3_naming_late() {
    let dir = tempfile::tempdir().unwrap();
    // The straight line takes 53,333 s; nothing arrives by 40,000 s.
    let s = scenario(dir.path(), POWER, "deadline_s = 40000.0");
    let o = asdplan(&[
        "plan",
        s.to_str().unwrap(),
        "--budget",
        "2000",
        "--no-baseline",
        "--backend",
        "cpu",
        "--json",
        "--quiet",
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feasible"], false);
    assert_eq!(v["reason"], "late", "{v}");
    // A deadline it can meet: the plan's energy is its time at 120 W.
    let s = scenario(dir.path(), POWER, "deadline_s = 60000.0");
    let o = asdplan(&[
        "plan",
        s.to_str().unwrap(),
        "--budget",
        "2000",
        "--no-baseline",
        "--backend",
        "cpu",
        "--json",
        "--quiet",
        "--out",
        dir.path().join("out2").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (t, wh) = (
        v["travel_time_s"].as_f64().unwrap(),
        v["energy_wh"].as_f64().unwrap(),
    );
    assert!(
        t <= 60_000.0 && (wh - t * 120.0 / 3600.0).abs() < 1e-6,
        "{t} {wh}"
    );
}

#[test]
fn bad_energy_keys_exit_2_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("battery_wh = 100.0", "", "vehicle.battery_wh"),
        (
            "[vehicle.power]\nhotel_w = -1.0\npropulsion_w = 100.0",
            "",
            "vehicle.power.hotel_w",
        ),
        (
            "[vehicle.power]\nhotel_w = 20.0\npropulsion_w = 0.0",
            "",
            "vehicle.power.propulsion_w",
        ),
        (
            "[vehicle.power]\nhotel_w = nan\npropulsion_w = 100.0",
            "",
            "vehicle.power.hotel_w",
        ),
        ("[vehicle.power]\nhotel_w = 20.0", "", "propulsion_w"),
        (
            &format!("battery_wh = -5.0\n{POWER}"),
            "",
            "vehicle.battery_wh",
        ),
        ("", "deadline_s = 0.0", "mission.deadline_s"),
        (
            "speed_range_mps = [2.0, 1.0]",
            "",
            "vehicle.speed_range_mps",
        ),
        (
            "speed_range_mps = [0.0, 1.0]",
            "",
            "vehicle.speed_range_mps[0]",
        ),
        (
            "speed_range_mps = [0.5, nan]",
            "",
            "vehicle.speed_range_mps[1]",
        ),
        ("", "deadline_s = inf", "mission.deadline_s"),
    ];
    for (vehicle, mission, key) in cases {
        let s = scenario(dir.path(), vehicle, mission);
        let o = asdplan(&[
            "eval",
            s.to_str().unwrap(),
            straight(dir.path()).to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{vehicle} {mission}: {err}");
        assert!(err.contains(key), "{key}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    // A paths file's speeds: missing where speed is a gene, outside the range, or given
    // where it is not.
    let genes = dir.path().join("genes");
    std::fs::create_dir(&genes).unwrap();
    let s = scenario(&genes, "speed_range_mps = [0.5, 2.0]", "");
    let line: Vec<[f64; 2]> = (1..=4).map(|j| [10.0 + 16.0 * j as f64, 50.0]).collect();
    let cases = [
        (serde_json::json!({ "paths": [line] }), "speeds_mps"),
        (
            serde_json::json!({ "paths": [line], "speeds_mps": [[1.0, 1.0, 3.0, 1.0]] }),
            "speeds_mps[0][2]",
        ),
        (
            serde_json::json!({ "paths": [line], "speeds_mps": [[1.0, 1.0]] }),
            "speeds_mps[0]",
        ),
    ];
    for (json, key) in cases {
        let p = genes.join("p.json");
        std::fs::write(&p, json.to_string()).unwrap();
        let o = asdplan(&["eval", s.to_str().unwrap(), p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains(key), "{key}: {err}");
    }
    let plain = scenario(dir.path(), "", "");
    let p = genes.join("p.json");
    let json = serde_json::json!({ "paths": [line], "speeds_mps": [[1.0, 1.0, 1.0, 1.0]] });
    std::fs::write(&p, json.to_string()).unwrap();
    let o = asdplan(&["eval", plain.to_str().unwrap(), p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("speeds_mps") && err.contains("no vehicle.speed_range_mps"),
        "{err}"
    );
}

/// A mission whose truth has a current against the route that the forecast lacks: the plan
/// (53,333 s, 1,777.8 Wh in still water) meets a 1,800 Wh battery and a 60,000 s deadline,
/// but in the truth's 0.2 m/s against it the flight takes 80 km / 1.3 m/s = 61,538 s. With
/// the battery the vehicle stops when it is spent, 1,800 Wh / 120 W = 54,000 s in; with the
/// deadline alone it arrives, late.
#[test]
fn a_mission_stops_where_the_battery_is_spent_and_arrives_late_after_the_deadline() {
    let dir = tempfile::tempdir().unwrap();
    let run = |vehicle: &str, mission: &str, name: &str| {
        let d = dir.path().join(name);
        std::fs::create_dir(&d).unwrap();
        let forecast = scenario(&d, vehicle, mission);
        let truth = d.join("truth.toml");
        let text = std::fs::read_to_string(&forecast).unwrap()
            + "[current]\nbackground_mps = [-0.2, 0.0]\n";
        std::fs::write(&truth, text).unwrap();
        let o = asdplan(&[
            "mission",
            forecast.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
            "--budget",
            "2000",
            "--no-baseline",
            "--backend",
            "cpu",
            "--json",
            "--out",
            d.join("m").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        let v: serde_json::Value =
            serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {err}"));
        v
    };
    let v = run(&format!("battery_wh = 1800.0\n{POWER}"), "", "battery");
    assert_eq!(v["succeeded"], false, "{v}");
    assert_eq!(v["failure"], "battery");
    let last = v["track"].as_array().unwrap().last().unwrap().clone();
    assert!(
        (last[2].as_f64().unwrap() - 54_000.0).abs() < 1e-6,
        "{last}"
    );
    assert!(
        (v["energy_wh"].as_f64().unwrap() - 1800.0).abs() < 1e-6,
        "{v}"
    );
    let v = run(POWER, "deadline_s = 60000.0", "late");
    assert_eq!(v["failure"], "late", "{v}");
    let last = v["track"].as_array().unwrap().last().unwrap().clone();
    assert!(
        (last[2].as_f64().unwrap() - 80_000.0 / 1.3).abs() < 1.0,
        "{last}"
    );
}

/// Speed genes (MODEL.md §21) in `eval`: `speeds_mps` beside `paths`; in still water at one
/// speed `V` everywhere the time is `d / V` and the energy `d (P_h / V + k V^2)`: 957.5 Wh
/// at the best speed 0.696 m/s. Random paths with random speeds in a uniform current against
/// the route agree with scripts/speed_reference.py (scipy's B-splines, numpy's cross
/// product) at 1e-9.
#[test]
fn speed_genes_are_timed_per_segment_as_an_independent_reading_says() {
    use rand::{RngExt, SeedableRng};
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(
        dir.path(),
        &format!("speed_range_mps = [0.5, 2.0]\n{POWER}"),
        "",
    );
    let line: Vec<[f64; 2]> = (1..=4).map(|j| [10.0 + 16.0 * j as f64, 50.0]).collect();
    let k = 100.0 / 1.5f64.powi(3);
    let best = (20.0 / (2.0 * k)).cbrt();
    let p = dir.path().join("p.json");
    let speeds = [vec![best; 4], vec![2.0; 4]];
    let json = serde_json::json!({ "paths": [line, line], "speeds_mps": speeds });
    std::fs::write(&p, json.to_string()).unwrap();
    let o = asdplan(&[
        "eval",
        s.to_str().unwrap(),
        p.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["results"];
    let t = r[0]["travel_time_s"].as_f64().unwrap();
    assert!((t - 80_000.0 / best).abs() < 1e-6 * t, "{t}");
    let wh = r[0]["energy_wh"].as_f64().unwrap();
    assert!((wh - 957.5).abs() < 0.05, "{wh}");
    assert!((r[1]["travel_time_s"].as_f64().unwrap() - 40_000.0).abs() < 1e-6);
    // Random paths and speeds in 0.3 m/s against the route, against the Python reading.
    let current = dir.path().join("current");
    std::fs::create_dir(&current).unwrap();
    let s = scenario(
        &current,
        &format!("speed_range_mps = [0.5, 2.0]\n{POWER}"),
        "",
    );
    let text = std::fs::read_to_string(&s).unwrap() + "[current]\nbackground_mps = [-0.3, 0.1]\n";
    std::fs::write(&s, text).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(21);
    let (mut paths, mut speeds) = (Vec::new(), Vec::new());
    for _ in 0..20 {
        let p: Vec<[f64; 2]> = (1..=4)
            .map(|j| [10.0 + 16.0 * j as f64, 50.0 + rng.random_range(-15.0..15.0)])
            .collect();
        paths.push(p);
        speeds.push(
            (0..4)
                .map(|_| rng.random_range(0.5..2.0))
                .collect::<Vec<f64>>(),
        );
    }
    let p = current.join("p.json");
    let json = serde_json::json!({ "paths": paths, "speeds_mps": speeds });
    std::fs::write(&p, json.to_string()).unwrap();
    let o = asdplan(&[
        "eval",
        s.to_str().unwrap(),
        p.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/speed_reference.py");
    let o = std::process::Command::new("python3")
        .args([script, s.to_str().unwrap(), p.to_str().unwrap()])
        .output()
        .expect("python3 runs (.ci/run installs numpy and scipy)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let want: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for i in 0..20 {
        for key in ["travel_time_s", "energy_wh"] {
            let (g, w) = (
                got["results"][i][key].as_f64().unwrap(),
                want["results"][i][key].as_f64().unwrap(),
            );
            assert!((g - w).abs() <= 1e-9 * w, "path {i} {key}: {g} against {w}");
        }
    }
}

/// Speed genes and a battery: the fastest plan spends the battery exactly. In still water
/// the fastest constant speed within `B` solves `d (P_h / V + k V^2) = B`: 1,500 Wh over
/// 80 km gives `V = 1.3307` m/s, 60,117 s (the top speed, 2 m/s, would spend 2,856 Wh).
#[test]
fn a_battery_makes_the_time_optimal_plan_slow_down_to_what_it_holds() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(
        dir.path(),
        &format!("speed_range_mps = [0.5, 2.0]\nbattery_wh = 1500.0\n{POWER}"),
        "",
    );
    let o = asdplan(&[
        "plan",
        s.to_str().unwrap(),
        "--backend",
        "cpu",
        "--json",
        "--quiet",
        "--out",
        dir.path().join("out").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The closed form: bisect d (P_h / V + k V^2) = B on [V*, V_max], where it increases.
    let k = 100.0 / 1.5f64.powi(3);
    let spend = |v: f64| 80_000.0 * (20.0 / v + k * v * v) / 3600.0;
    let (mut lo, mut hi) = ((20.0 / (2.0 * k)).cbrt(), 2.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if spend(mid) > 1500.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let want = 80_000.0 / lo;
    let t = v["travel_time_s"].as_f64().unwrap();
    assert!(
        t >= want * (1.0 - 1e-9) && t <= want * 1.005,
        "{t} against {want}"
    );
    assert!(v["energy_wh"].as_f64().unwrap() <= 1500.0, "{v}");
    let speed = v["path"][10]["speed_mps"].as_f64().unwrap();
    assert!((speed - lo).abs() < 0.01, "{speed} against {lo}");
    // path.csv carries each point's speed last.
    let csv = std::fs::read_to_string(dir.path().join("out/path.csv")).unwrap();
    let mut rows = csv.lines();
    assert_eq!(rows.next(), Some("x_m,y_m,t_s,speed_mps"));
    let row: Vec<f64> = (rows.nth(10).unwrap().split(','))
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(row.len(), 4);
    assert!((row[3] - speed).abs() < 1e-12, "{row:?}");
    // The graph baseline and the level set fly at one speed: refused, exit 2.
    for args in [
        vec!["plan", s.to_str().unwrap(), "--algo", "graph"],
        vec!["plan", s.to_str().unwrap(), "--algo", "levelset"],
    ] {
        let o = asdplan(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("speed_range_mps") && !err.contains("panicked"),
            "{err}"
        );
    }
}

/// `plan --objective energy` against MODEL.md §21's closed forms over 80 km (20 W hotel,
/// 100 W of propulsion at 1.5 m/s, speeds in [0.5, 2] m/s): in still water the best speed
/// `V* = (P_h / 2k)^(1/3)` = 0.696 m/s and 957.5 Wh; with a 60,000 s deadline the speed that
/// just meets it, 1.333 m/s, and 1,503.9 Wh; with 0.3 m/s along the route the root of
/// `2k V^3 + 3k c V^2 - P_h = 0` and 651.0 Wh. The plan is within 0.5 % of each and never
/// below it.
#[test]
fn the_energy_objective_meets_the_closed_forms() {
    let k = 100.0 / 1.5f64.powi(3);
    let d = 80_000.0;
    let energy = |v: f64, c: f64| d / (v + c) * (20.0 + k * v.powi(3)) / 3600.0;
    let root = |c: f64| {
        let (mut lo, mut hi) = (0.0f64, 2.0f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if 2.0 * k * mid.powi(3) + 3.0 * k * c * mid * mid - 20.0 > 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        lo
    };
    let cases = [
        ("", "", energy((20.0 / (2.0 * k)).cbrt(), 0.0), 957.5),
        (
            "",
            "deadline_s = 60000.0",
            energy(d / 60_000.0, 0.0),
            1503.9,
        ),
        (
            "[current]\nbackground_mps = [0.3, 0.0]\n",
            "",
            energy(root(0.3), 0.3),
            651.0,
        ),
    ];
    for (i, (current, mission, want, published)) in cases.into_iter().enumerate() {
        assert!(
            (want - published).abs() < 0.05,
            "{want} against {published}"
        );
        let dir = tempfile::tempdir().unwrap();
        let s = scenario(
            dir.path(),
            &format!("speed_range_mps = [0.5, 2.0]\n{POWER}"),
            mission,
        );
        let text = std::fs::read_to_string(&s).unwrap() + current;
        std::fs::write(&s, text).unwrap();
        let o = asdplan(&[
            "plan",
            s.to_str().unwrap(),
            "--objective",
            "energy",
            "--backend",
            "cpu",
            "--json",
            "--quiet",
            "--out",
            dir.path().join("out").to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{i}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let wh = v["energy_wh"].as_f64().unwrap();
        assert!(
            wh >= want * (1.0 - 1e-9) && wh <= want * 1.005,
            "{i}: {wh} against {want}"
        );
        assert_eq!(v["best_cost_s"].as_f64(), Some(wh));
        assert_eq!(v["settings"]["objective"], "energy");
        assert!(v.get("gap").is_none());
    }
    // Energy needs a power model.
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(dir.path(), "", "");
    let o = asdplan(&["plan", s.to_str().unwrap(), "--objective", "energy"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("objective") && err.contains("[vehicle.power]"),
        "{err}"
    );
}

/// `plan --objective pareto`: a front whose ends are the time and energy plans (the fastest
/// at V_max, 40,000 s; the least energy, 957.5 Wh), each point beating the next in time and
/// losing in energy; `front.json` and its figure written.
#[test]
fn the_pareto_front_runs_from_the_time_plan_to_the_energy_plan() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenario(
        dir.path(),
        &format!("speed_range_mps = [0.5, 2.0]\n{POWER}"),
        "",
    );
    let out = dir.path().join("front");
    let o = asdplan(&[
        "plan",
        s.to_str().unwrap(),
        "--objective",
        "pareto",
        "--backend",
        "cpu",
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() >= 5, "{v}");
    let (t, e) = (
        |p: &serde_json::Value| p["travel_time_s"].as_f64().unwrap(),
        |p: &serde_json::Value| p["energy_wh"].as_f64().unwrap(),
    );
    assert!((t(&pts[0]) - 40_000.0).abs() < 1e-3, "{}", pts[0]);
    let k = 100.0 / 1.5f64.powi(3);
    let v_best = (20.0 / (2.0 * k)).cbrt();
    let least = 80_000.0 * (20.0 / v_best + k * v_best * v_best) / 3600.0;
    let last = pts.last().unwrap();
    assert!(
        e(last) >= least * (1.0 - 1e-9) && e(last) <= least * 1.005,
        "{last}"
    );
    for w in pts.windows(2) {
        assert!(
            t(&w[0]) < t(&w[1]) && e(&w[0]) > e(&w[1]),
            "{} then {}",
            w[0],
            w[1]
        );
    }
    // The same answers as the single objectives' plans.
    for (objective, i) in [("time", 0), ("energy", pts.len() - 1)] {
        let o = asdplan(&[
            "plan",
            s.to_str().unwrap(),
            "--objective",
            objective,
            "--backend",
            "cpu",
            "--json",
            "--quiet",
        ]);
        let single: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            single["travel_time_s"], pts[i]["travel_time_s"],
            "{objective}"
        );
    }
    let written = std::fs::read_to_string(out.join("front.json")).unwrap();
    let again: serde_json::Value = serde_json::from_str(&written).unwrap();
    assert_eq!(again["points"], v["points"]);
    let svg = std::fs::read_to_string(out.join("front.svg")).unwrap();
    assert!(
        svg.contains("least energy") && asdplan::output::plot::incomplete(svg.as_bytes()).is_none()
    );
}

/// A mission with speed genes (MODEL.md §21) flies each piece at its planned speed. In a
/// truth that is its forecast, an energy plan (still water's best speed, 0.696 m/s, where
/// `P = 1.5 P_h = 30 W`) arrives when it said and spends still water's 957.5 Wh, re-plans
/// and all. In a truth with 0.2 m/s against the route and a 1,000 Wh battery, it runs out
/// where the energy spent reaches the battery: 1,000 Wh at 30 W, 120,000 s into the
/// mission. A front is not a plan to fly: `--objective pareto` is exit 2.
#[test]
fn a_mission_with_speed_genes_flies_each_piece_at_its_speed() {
    let dir = tempfile::tempdir().unwrap();
    let genes = format!("speed_range_mps = [0.5, 2.0]\n{POWER}");
    let forecast = scenario(dir.path(), &genes, "");
    let mission = |truth: &Path, extra: &[&str]| {
        let mut args = vec![
            "mission",
            forecast.to_str().unwrap(),
            "--truth",
            truth.to_str().unwrap(),
            "--objective",
            "energy",
            "--budget",
            "3000",
            "--backend",
            "cpu",
            "--json",
            "--quiet",
        ];
        args.extend_from_slice(extra);
        asdplan(&args)
    };
    let out = dir.path().join("same");
    let o = mission(
        &forecast,
        &["--replan-every", "30000", "--out", out.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["succeeded"], true, "{v}");
    let predicted = v["plans"][0]["predicted_arrival_s"].as_f64().unwrap();
    let flown = v["executed_time_s"].as_f64().unwrap();
    assert!(
        (flown - predicted).abs() <= 1e-6 * predicted,
        "{flown} against {predicted}"
    );
    assert!(v["plans"].as_array().unwrap().len() >= 3, "re-planned: {v}");
    let wh = v["energy_wh"].as_f64().unwrap();
    let k = 100.0 / 1.5f64.powi(3);
    let best = (20.0 / (2.0 * k)).cbrt();
    let closed = 80_000.0 * (20.0 / best + k * best * best) / 3600.0;
    assert!(
        wh >= closed * (1.0 - 1e-9) && wh <= closed * 1.005,
        "{wh} Wh against {closed}"
    );

    let truth = dir.path().join("truth.toml");
    let text = std::fs::read_to_string(&forecast)
        .unwrap()
        .replace("[vehicle]\n", "[vehicle]\nbattery_wh = 1000.0\n")
        + "[current]\nbackground_mps = [-0.2, 0.0]\n";
    std::fs::write(&truth, text).unwrap();
    let o = mission(
        &truth,
        &["--out", dir.path().join("short").to_str().unwrap()],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["failure"], "battery", "{v}");
    assert!(
        (v["energy_wh"].as_f64().unwrap() - 1000.0).abs() < 1e-6,
        "{v}"
    );
    let last = v["track"].as_array().unwrap().last().unwrap().clone();
    let t = last[2].as_f64().unwrap();
    assert!((t - 120_000.0).abs() < 0.01 * 120_000.0, "{t}");

    let o = asdplan(&[
        "mission",
        forecast.to_str().unwrap(),
        "--truth",
        forecast.to_str().unwrap(),
        "--objective",
        "pareto",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--objective pareto"), "{err}");
}
