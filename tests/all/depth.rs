//! 3-D paths (MODEL.md §19) against closed forms: no current, a current that decays with
//! depth along and across the route, a dive's 3-D direction, the pitch limit, obstacles
//! with a depth range, the domain's floor, and the scenario keys' checks.

use std::path::Path;

use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::{CpuEvaluator, Evaluation, Evaluator, Failure, Scenario};

/// A 3-D scenario: S at `(10, 10)` and D at `(60, 10)` (50 km east) at the depths given,
/// 1000 m cells, V = 2 m/s, `extra` TOML appended (current, obstacles).
fn scenario(start_z: f64, goal_z: f64, domain: &str, extra: &str) -> Scenario {
    let text = format!(
        r#"
name = "depth"
[domain]
width = 100.0
height = 40.0
{domain}
[vehicle]
speed_mps = 2.0
[mission]
start = [10.0, 10.0]
goal = [60.0, 10.0]
start_depth_m = {start_z}
goal_depth_m = {goal_z}
[path]
control_points = 4
knots = 200
{extra}
"#
    );
    Scenario::from_toml(&text, Path::new("depth.toml")).unwrap()
}

const DEEP: &str = "depth_m = 500.0";

/// Control points evenly along the straight line from S to D, depths included: the spline
/// is then that line, and its length the 3-D distance.
fn straight(s: &Scenario) -> Vec<f64> {
    let d = s.depth.unwrap();
    let m = s.path.control_points;
    (1..=m)
        .flat_map(|j| {
            let f = j as f64 / (m + 1) as f64;
            [
                s.start[0] + f * (s.goal[0] - s.start[0]),
                s.start[1] + f * (s.goal[1] - s.start[1]),
                d.start_m + f * (d.goal_m - d.start_m),
            ]
        })
        .collect()
}

/// The same straight line at a constant depth `z` (S and D given at `z` too).
fn level(s: &Scenario) -> Vec<f64> {
    straight(s)
}

fn eval(s: &Scenario, cps: &[f64]) -> Evaluation {
    let mut ev = CpuEvaluator::new(s);
    let mut out = [Evaluation::UNEVALUATED];
    ev.evaluate(cps, &mut out).unwrap();
    out[0]
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn still_water_takes_the_3d_length_over_the_speed() {
    let s = scenario(0.0, 200.0, DEEP, "");
    let e = eval(&s, &straight(&s));
    let want = (50_000f64.powi(2) + 200f64.powi(2)).sqrt() / 2.0;
    assert!(e.feasible(), "{e:?}");
    assert!(close(e.cost_s, want, 1e-12), "{} vs {want}", e.cost_s);
    // Longer than the horizontal distance alone: the depth counts.
    assert!(e.cost_s > 25_000.0 + 0.19);
}

#[test]
fn a_current_along_the_route_decays_with_depth() {
    // c = 1 m/s east, H = 100 m: at depth z the vehicle makes 2 + exp(-z / 100) m/s.
    let current = "[current]\nbackground_mps = [1.0, 0.0]\ndecay_depth_m = 100.0";
    for z in [0.0, 100.0, 250.0] {
        let s = scenario(z, z, DEEP, current);
        let e = eval(&s, &level(&s));
        let want = 50_000.0 / (2.0 + (-z / 100.0f64).exp());
        assert!(
            close(e.cost_s, want, 1e-12),
            "z {z}: {} vs {want}",
            e.cost_s
        );
    }
    // Without a decay depth the current is the same at every depth.
    let s = scenario(250.0, 250.0, DEEP, "[current]\nbackground_mps = [1.0, 0.0]");
    assert!(close(eval(&s, &level(&s)).cost_s, 50_000.0 / 3.0, 1e-12));
}

#[test]
fn a_current_across_the_route_is_cancelled_at_every_depth() {
    // c = 1.5 m/s north across an eastward route: g = sqrt(V^2 - c(z)^2).
    let current = "[current]\nbackground_mps = [0.0, 1.5]\ndecay_depth_m = 200.0";
    for z in [0.0, 150.0] {
        let s = scenario(z, z, DEEP, current);
        let c = 1.5 * (-z / 200.0f64).exp();
        let want = 50_000.0 / (4.0 - c * c).sqrt();
        let e = eval(&s, &level(&s));
        assert!(
            close(e.cost_s, want, 1e-12),
            "z {z}: {} vs {want}",
            e.cost_s
        );
    }
    // Stronger than the vehicle at the surface: current_too_strong there, none deep down.
    let strong = "[current]\nbackground_mps = [0.0, 3.0]\ndecay_depth_m = 100.0";
    let s = scenario(0.0, 0.0, DEEP, strong);
    let e = eval(&s, &level(&s));
    assert_eq!(
        (e.failure, e.travel_time_s),
        (Some(Failure::CurrentTooStrong), None)
    );
    let s = scenario(300.0, 300.0, DEEP, strong);
    let c = 3.0 * (-3.0f64).exp();
    assert!(close(
        eval(&s, &level(&s)).cost_s,
        50_000.0 / (4.0 - c * c).sqrt(),
        1e-12
    ));
}

#[test]
fn a_dive_uses_only_the_part_of_the_current_along_its_3d_direction() {
    // One cell east while diving 400 m (21.8 degrees): d = (1000, 0, 400) / L. A current of
    // 1 m/s east gives c_par = 1000 / L and c_perp^2 = 1 - c_par^2 = 400^2 / L^2.
    let text = format!(
        r#"
name = "dive"
[domain]
width = 10.0
height = 10.0
{DEEP}
[vehicle]
speed_mps = 2.0
[mission]
start = [2.0, 5.0]
goal = [3.0, 5.0]
goal_depth_m = 400.0
[path]
control_points = 1
knots = 10
[current]
background_mps = [1.0, 0.0]
"#
    );
    let s = Scenario::from_toml(&text, Path::new("dive.toml")).unwrap();
    let l = (1000f64.powi(2) + 400f64.powi(2)).sqrt();
    let (c_par, c_perp2) = (1000.0 / l, (400.0 / l).powi(2));
    let want = l / (c_par + (4.0 - c_perp2).sqrt());
    let e = eval(&s, &[2.5, 5.0, 200.0]);
    assert!(close(e.cost_s, want, 1e-12), "{} vs {want}", e.cost_s);
}

#[test]
fn the_pitch_limit_makes_a_steep_climb_infeasible() {
    // One cell (1000 m) horizontally: 500 m of depth is 26.6 degrees, 700 m is 35.
    let text = |goal_z: f64, pitch: &str| {
        format!(
            "name = \"climb\"\n[domain]\nwidth = 10.0\nheight = 10.0\ndepth_m = 1000.0\n[vehicle]\n\
             speed_mps = 2.0\n{pitch}\n[mission]\nstart = [2.0, 5.0]\ngoal = [3.0, 5.0]\n\
             start_depth_m = {goal_z}\n[path]\ncontrol_points = 1\nknots = 10\n"
        )
    };
    let at = |z: f64, pitch: &str| {
        let s = Scenario::from_toml(&text(z, pitch), Path::new("climb.toml")).unwrap();
        eval(&s, &[2.5, 5.0, z / 2.0])
    };
    let ok = at(500.0, "");
    assert!(ok.feasible(), "{ok:?}");
    let want = (1000f64.powi(2) + 500f64.powi(2)).sqrt() / 2.0;
    assert!(close(ok.cost_s, want, 1e-12));
    let steep = at(700.0, "");
    assert_eq!(
        (steep.failure, steep.travel_time_s),
        (Some(Failure::TooSteep), None)
    );
    // A vehicle that may pitch 40 degrees flies it.
    assert!(at(700.0, "max_pitch_deg = 40.0").feasible());
}

#[test]
fn an_obstacle_holds_only_between_its_depths() {
    let obstacle =
        |range: &str| format!("[[obstacles]]\ncenter = [35.0, 10.0]\nsigma = 2.0\n{range}");
    for (range, z, collides) in [
        ("depth_m = [0.0, 150.0]", 100.0, true),
        ("depth_m = [0.0, 150.0]", 200.0, false),
        ("depth_m = [300.0, 500.0]", 200.0, false),
        ("depth_m = [300.0, 500.0]", 400.0, true),
        ("", 450.0, true),
    ] {
        let s = scenario(z, z, DEEP, &obstacle(range));
        let e = eval(&s, &level(&s));
        assert_eq!(
            e.failure == Some(Failure::Collision),
            collides,
            "{range} at {z}: {e:?}"
        );
        if !collides {
            assert!(close(e.cost_s, 25_000.0, 1e-12));
        }
    }
}

#[test]
fn a_path_below_the_floor_leaves_the_domain() {
    let s = scenario(400.0, 400.0, DEEP, "");
    let mut cps = level(&s);
    cps[5] = 900.0; // the second control point far below 500 m
    let e = eval(&s, &cps);
    assert_eq!(e.failure, Some(Failure::OutOfDomain));
    assert!(e.travel_time_s.is_some());
}

#[test]
fn depth_genes_map_to_control_points_and_back() {
    let s = Scenario::from_toml(
        &format!(
            "name = \"g\"\n[domain]\nwidth = 100.0\nheight = 40.0\n{DEEP}\n[vehicle]\n\
             speed_mps = 2.0\n[mission]\nstart = [10.0, 10.0]\ngoal = [60.0, 10.0]\n[path]\n\
             control_points = 4\nknots = 50\ndepth_bounds_m = [50.0, 300.0]\n"
        ),
        Path::new("g.toml"),
    )
    .unwrap();
    for scheme in [Scheme::Fs, Scheme::Cc, Scheme::Asd { per_annulus: 1 }] {
        let e = Encoding::new(&s, scheme).unwrap();
        assert_eq!((e.dims, e.genes()), (3, 12));
        for j in 0..4 {
            assert_eq!((e.lo[3 * j + 2], e.hi[3 * j + 2]), (50.0, 300.0));
        }
        let genes: [f64; 12] = [
            10_000.0, 1.2, 60.0, 20_000.0, 1.5, 120.0, 30_000.0, 1.6, 250.0, 40_000.0, 1.55, 80.0,
        ];
        let mut g = genes;
        // Clamp into this scheme's s bounds first (CC fixes them).
        for j in 0..4 {
            g[3 * j] = g[3 * j].clamp(e.lo[3 * j], e.hi[3 * j]);
        }
        let mut p = [0.0; 12];
        e.to_points(&g, &mut p);
        for j in 0..4 {
            let (dx, dy) = (p[3 * j] - 10.0, p[3 * j + 1] - 10.0);
            assert!((dx.hypot(dy) * 1000.0 - g[3 * j]).abs() < 1e-9);
            assert_eq!(p[3 * j + 2], g[3 * j + 2]);
        }
        let back = e.to_genes(&p);
        for (a, b) in back.iter().zip(&g) {
            assert!((a - b).abs() < 1e-9, "{back:?} vs {g:?}");
        }
    }
}

#[test]
fn three_d_keys_are_checked_and_named() {
    let base = |domain: &str, more: &str| {
        format!(
            "name = \"k\"\n[domain]\nwidth = 100.0\nheight = 40.0\n{domain}\n[vehicle]\n\
             speed_mps = 2.0\n{more}\n[mission]\nstart = [10.0, 10.0]\ngoal = [60.0, 10.0]\n\
             [path]\ncontrol_points = 4\nknots = 50\n"
        )
    };
    let err = |text: String| {
        Scenario::from_toml(&text, Path::new("k.toml"))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    // A 3-D key in a 2-D scenario.
    let e = err(base("", "max_pitch_deg = 20.0"));
    assert!(
        e.contains("vehicle.max_pitch_deg") && e.contains("domain.depth_m"),
        "{e}"
    );
    let e = err(base("depth_m = -5.0", ""));
    assert!(e.contains("domain.depth_m"), "{e}");
    let e = err(base(DEEP, "max_pitch_deg = 90.0"));
    assert!(
        e.contains("vehicle.max_pitch_deg") && e.contains("(0, 90)"),
        "{e}"
    );
    let e = err(base(DEEP, "").replace("[path]", "start_depth_m = 600.0\n[path]"));
    assert!(
        e.contains("mission.start_depth_m") && e.contains("[0, domain.depth_m = 500]"),
        "{e}"
    );
    let e = err(base(DEEP, "") + "depth_bounds_m = [300.0, 100.0]\n");
    assert!(
        e.contains("path.depth_bounds_m") && e.contains("lower <= upper"),
        "{e}"
    );
    let e = err(base(DEEP, "")
        + "[[obstacles]]\ncenter = [30.0, 10.0]\nsigma = 1.0\ndepth_m = [200.0, 100.0]\n");
    assert!(
        e.contains("obstacles[0].depth_m") && e.contains("z_top < z_bottom"),
        "{e}"
    );
    let e = err(base(DEEP, "") + "[current]\ndecay_depth_m = 0.0\n");
    assert!(e.contains("current.decay_depth_m"), "{e}");
    let e = err(base(DEEP, "") + "[current.grid]\nfile = \"x.nc\"\ndepth_index = 0\n");
    assert!(
        e.contains("current.grid.depth_index") && e.contains("3-D"),
        "{e}"
    );
    // A start inside an obstacle counts only where the start's depth is in its range.
    let ob = "[[obstacles]]\ncenter = [10.0, 10.0]\nsigma = 1.0\ndepth_m = [100.0, 200.0]\n";
    assert!(Scenario::from_toml(&(base(DEEP, "") + ob), Path::new("k.toml")).is_ok());
    let inside = base(DEEP, "").replace("[path]", "start_depth_m = 150.0\n[path]") + ob;
    let e = err(inside);
    assert!(
        e.contains("obstacles[0].center") && e.contains("mission.start free"),
        "{e}"
    );
}

fn bundled() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/deep-route.toml")
}

#[test]
fn eval_takes_xyz_control_points_and_names_too_steep() {
    let dir = tempfile::tempdir().unwrap();
    let paths = dir.path().join("p.json");
    // At the surface (against the current, through the shallow obstacle), at 300 m, and a
    // dive to 300 m in the first 100 m of the way.
    let line = |z: f64| -> Vec<[f64; 3]> {
        (1..=6)
            .map(|j| [10.0 + 10.0 * j as f64, 10.0 + 10.0 * j as f64, z])
            .collect()
    };
    let mut steep = line(300.0);
    steep[0] = [10.1, 10.1, 300.0];
    let json = serde_json::json!({ "paths": [line(0.0), line(300.0), steep] });
    std::fs::write(&paths, json.to_string()).unwrap();
    let o = crate::asdplan(&[
        "eval",
        bundled().to_str().unwrap(),
        paths.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r[0]["reason"], "collision");
    let (surface, deep) = (
        r[0]["travel_time_s"].as_f64().unwrap(),
        r[1]["cost_s"].as_f64().unwrap(),
    );
    assert!(deep < surface / 4.0, "deep {deep} s, surface {surface} s");
    assert_eq!(r[2]["reason"], "too_steep");
    assert!(r[2]["travel_time_s"].is_null());
    // 2-D points for a 3-D scenario are named, exit 2.
    std::fs::write(
        &paths,
        r#"{"paths": [[[1, 2], [3, 4], [5, 6], [7, 8], [9, 10], [11, 12]]]}"#,
    )
    .unwrap();
    let o = crate::asdplan(&["eval", bundled().to_str().unwrap(), paths.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("paths[0][0]") && err.contains("[x, y, z]"),
        "{err}"
    );
    let scenario = bundled();
    let scenario = scenario.to_str().unwrap();
    for args in [
        vec!["plan", scenario, "--reference", "levelset"],
        vec!["plan", bundled().to_str().unwrap(), "--algo", "levelset"],
    ] {
        let o = crate::asdplan(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("3-D") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn the_default_plan_finds_the_deep_route_on_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("deep");
    let o = crate::asdplan(&[
        "plan",
        bundled().to_str().unwrap(),
        "--budget",
        "60000",
        "--backend",
        "cpu",
        // On its own: from random genes, no reference's seed.
        "--no-baseline",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    let best = v["best_cost_s"].as_f64().unwrap();
    // The straight surface line takes ~298,000 s (and collides); at 300 m ~60,000 s.
    assert!(best < 62_000.0, "{best}");
    assert!(v.get("gap").is_none(), "no reference asked for");
    let cps = v["control_points_cells"].as_array().unwrap();
    assert!(cps.iter().all(|p| p.as_array().unwrap().len() == 3));
    let csv = std::fs::read_to_string(out.join("path.csv")).unwrap();
    assert!(csv.starts_with("x_m,y_m,t_s,z_m\n"), "{csv}");
    let section = std::fs::read_to_string(out.join("depth.svg")).unwrap();
    assert!(section.contains("depth along the path") && section.contains("sea floor (500 m)"));
    assert!(out.join("depth.png").exists());
    let deepest = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(deepest > 150.0, "the path stays shallow: {deepest} m");
    // Every point of result.json's path has its depth.
    assert!(
        v["path"]
            .as_array()
            .unwrap()
            .iter()
            .all(|p| p["z_m"].is_number())
    );
    // Exports keep it: CSV's depth_m column, ROS's z up (-depth), MOOS a depth per leg.
    let result = out.join("result.json");
    let export =
        |format: &str| crate::asdplan(&["export", result.to_str().unwrap(), "--format", format]);
    let o = export("csv");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = String::from_utf8(o.stdout).unwrap();
    assert!(
        csv.starts_with("lon,lat,x_m,y_m,eta_s,heading_deg,depth_m\n"),
        "{csv}"
    );
    let max_depth = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap())
        .fold(0.0, f64::max);
    assert!(max_depth > 150.0, "{csv}");
    let ros = String::from_utf8(export("ros").stdout).unwrap();
    assert!(ros.contains("z: -"), "{ros}");
    let o = export("moos");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let moos = String::from_utf8(o.stdout).unwrap();
    let depths: Vec<f64> = moos
        .lines()
        .filter_map(|l| l.trim().strip_prefix("depth     = "))
        .map(|d| d.parse().unwrap())
        .collect();
    let legs = moos.matches("Behavior = BHV_Waypoint").count();
    assert!(legs >= 2 && depths.len() == legs, "{moos}");
    assert!(depths.iter().any(|&d| d > 150.0), "{moos}");
}

#[test]
fn cpu_eval_matches_the_independent_python_reading_of_section_19() {
    // scripts/depth_reference.py: Cox-de Boor per coordinate, |c x d| for the current
    // across, the pitch as an angle; paths and results stored beside the scenario.
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/depth");
    // The stored files are the script's own: run again on a copy, it writes the same bytes.
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        data.join("reference.toml"),
        dir.path().join("reference.toml"),
    )
    .unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/depth_reference.py");
    let o = std::process::Command::new("python3")
        .arg(script)
        .arg(dir.path().join("reference.toml"))
        .output()
        .expect(
            "python3 runs (the reference imports grid_reference.py: .ci/run installs its packages)",
        );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["reference.paths.json", "reference.expected.json"] {
        let again = std::fs::read(dir.path().join(f)).unwrap();
        assert!(
            again == std::fs::read(data.join(f)).unwrap(),
            "{f} differs from the script's"
        );
    }
    let s = Scenario::load(&data.join("reference.toml")).unwrap();
    let text = std::fs::read_to_string(data.join("reference.paths.json")).unwrap();
    let cps = asdplan::evaluation::wire::parse_paths(&text, Path::new("p"), 5, 3).unwrap();
    let n = cps.len() / 15;
    let mut got = vec![Evaluation::UNEVALUATED; n];
    CpuEvaluator::new(&s).evaluate(&cps, &mut got).unwrap();
    let want: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(data.join("reference.expected.json")).unwrap(),
    )
    .unwrap();
    let want = want["results"].as_array().unwrap();
    assert_eq!(want.len(), n);
    let mut reasons = std::collections::BTreeSet::new();
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let reason = w["reason"].as_str();
        assert_eq!(g.failure.map(|f| f.as_str()), reason, "path {i}");
        reasons.insert(reason.unwrap_or("feasible"));
        match (g.travel_time_s, w["travel_time_s"].as_f64()) {
            (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-9 * b, "path {i}: {a} vs {b}"),
            (None, None) => {}
            other => panic!("path {i}: travel times {other:?}"),
        }
    }
    // The fixture meets every reason a 3-D analytic scenario has.
    let all = [
        "collision",
        "current_too_strong",
        "feasible",
        "out_of_domain",
        "too_steep",
    ];
    assert_eq!(reasons.into_iter().collect::<Vec<_>>(), all);
}

#[test]
fn compare_on_a_3d_scenario_measures_against_the_graph_over_depth_layers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let scenario = bundled();
    let o = crate::asdplan(&[
        "compare",
        scenario.to_str().unwrap(),
        "--pop",
        "8",
        "--iters",
        "2",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert!(!v["baseline"].is_null(), "{v}");
    let row = &v["results"][0];
    assert_eq!(row["control_points_cells"][0].as_array().unwrap().len(), 3);
}

/// The z-level fixture (scripts/make_grids.py's `write_zlevel`) with S and D at `z`, to
/// `goal_x` km east along y = 50 km.
fn zlevel(z: f64, goal_x: f64) -> Scenario {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let text = std::fs::read_to_string(data.join("zlevel.toml"))
        .unwrap()
        .replace("start_depth_m = 150.0", &format!("start_depth_m = {z}"))
        .replace("goal_depth_m = 150.0", &format!("goal_depth_m = {z}"))
        .replace("goal = [50.0, 50.0]", &format!("goal = [{goal_x}, 50.0]"));
    Scenario::from_toml(&text, &data.join("zlevel-test.toml")).unwrap()
}

#[test]
fn a_z_level_grid_is_linear_between_its_levels_and_stops_at_the_floor() {
    // Levels 0, 100, 200, 400 m: 1.5 m/s at 0 deg, 1.0 at 30, 0.5 at 60, 0 at 90 (from east).
    let level = |k: usize| {
        let (s, a): (f64, f64) = [(1.5, 0.0), (1.0, 30.0), (0.5, 60.0), (0.0, 90.0)][k];
        [s * a.to_radians().cos(), s * a.to_radians().sin()]
    };
    for (z, k, w) in [
        (0.0, 0, 0.0),
        (50.0, 0, 0.5),
        (150.0, 1, 0.5),
        (300.0, 2, 0.5),
    ] {
        let s = zlevel(z, 50.0);
        let (a, b) = (level(k), level(k + 1));
        let c = [(1.0 - w) * a[0] + w * b[0], (1.0 - w) * a[1] + w * b[1]];
        // Due east for 40 km: c_par = u, c_perp = v.
        let want = 40_000.0 / (c[0] + (4.0 - c[1] * c[1]).sqrt());
        let e = eval(&s, &level_path(&s));
        assert!(e.feasible(), "z {z}: {e:?}");
        assert!(close(e.cost_s, want, 1e-9), "z {z}: {} vs {want}", e.cost_s);
    }
    // At 300 m the 400 m level is land from 60 km east: a path that dives there from S
    // and D at 150 m (water to 75 km) meets the floor.
    let s = zlevel(150.0, 70.0);
    let mut dive = level_path(&s);
    for z in dive.iter_mut().skip(2).step_by(3) {
        *z = 300.0;
    }
    let e = eval(&s, &dive);
    assert_eq!((e.failure, e.travel_time_s), (Some(Failure::Land), None));
    // S or D itself there is refused when the scenario is read, naming the key, the depth
    // and the nearest point at sea at that depth (exit 2 at the CLI).
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let text = std::fs::read_to_string(data.join("zlevel.toml"))
        .unwrap()
        .replace("goal_depth_m = 150.0", "goal_depth_m = 300.0")
        .replace("goal = [50.0, 50.0]", "goal = [70.0, 50.0]");
    let e = Scenario::from_toml(&text, &data.join("zlevel-test.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mission.goal")
            && e.contains("[70.00, 50.00] cells")
            && e.contains("at 300 m; the nearest point at sea at 300 m is [55.00, "),
        "{e}"
    );
    // At 150 m it passes (both bracketing levels are water to 80 km).
    assert!(eval(&zlevel(150.0, 70.0), &level_path(&zlevel(150.0, 70.0))).feasible());
}

/// Control points on the straight line from S to D (all at S's depth).
fn level_path(s: &Scenario) -> Vec<f64> {
    straight(s)
}

#[test]
fn grids_in_3d_need_a_depth_axis() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let text = std::fs::read_to_string(data.join("tide-uniform.toml"))
        .unwrap()
        .replace("[domain]", "[domain]\ndepth_m = 300.0");
    let e = Scenario::from_toml(&text, &data.join("t.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("current.grid") && e.contains("a depth dimension"),
        "{e}"
    );
    // A CROCO file's s-levels are fractions of the local depth, not metres: refused.
    let text = std::fs::read_to_string(data.join("croco.toml"))
        .unwrap()
        .replace("[domain]", "[domain]\ndepth_m = 300.0")
        .replace("depth_index = 0\n", "");
    let e = Scenario::from_toml(&text, &data.join("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("s_rho") && e.contains("z-levels in"), "{e}");
    // The default plan runs on the z-level grid and stays clear of the floor.
    let o = crate::asdplan(&[
        "plan",
        data.join("zlevel.toml").to_str().unwrap(),
        "--budget",
        "20000",
        "--quiet",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["feasible"], true);
}

#[test]
fn a_3d_mission_flies_and_replans_at_depth() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = bundled();
    let scenario = scenario.to_str().unwrap();
    // Flown once in a truth equal to the forecast, the plan takes the time it was planned
    // at: the flight's §19 timing is the evaluator's.
    let plan = crate::asdplan(&[
        "plan",
        scenario,
        "--budget",
        "6000",
        "--no-baseline",
        "--quiet",
        "--json",
    ]);
    assert!(
        plan.status.success(),
        "{}",
        String::from_utf8_lossy(&plan.stderr)
    );
    let planned: serde_json::Value = serde_json::from_slice(&plan.stdout).unwrap();
    let planned = planned["best_cost_s"].as_f64().unwrap();
    let out = dir.path().join("m");
    let o = crate::asdplan(&[
        "mission",
        scenario,
        "--truth",
        scenario,
        "--budget",
        "6000",
        "--replan-every",
        "20000",
        "--no-baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("mission.json")).unwrap()).unwrap();
    let once = m["once"]["executed_time_s"].as_f64().unwrap();
    assert!(
        (once - planned).abs() <= 1e-9 * planned,
        "{once} vs {planned}"
    );
    assert_eq!(m["succeeded"], true);
    let track = m["track"].as_array().unwrap();
    let depths = m["track_depths_m"].as_array().unwrap();
    assert_eq!(track.len(), depths.len());
    assert!(
        depths.iter().any(|z| z.as_f64().unwrap() > 150.0),
        "the deep route"
    );
    // Every re-plan starts at the vehicle's depth then.
    let plans = m["plans"].as_array().unwrap();
    assert!(plans.len() >= 2);
    for p in &plans[1..] {
        let epoch = p["epoch_s"].as_f64().unwrap();
        let k = track
            .iter()
            .position(|q| (q[2].as_f64().unwrap() - epoch).abs() < 1e-6)
            .unwrap();
        assert_eq!(p["start_depth_m"], depths[k]);
        assert_eq!(p["control_points"][0].as_array().unwrap().len(), 3);
    }
    assert!(out.join("depth.svg").exists());
    let o = crate::asdplan(&[
        "export",
        out.join("mission.json").to_str().unwrap(),
        "--format",
        "csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .starts_with("lon,lat,x_m,y_m,eta_s,heading_deg,depth_m\n")
    );
    // A 2-D truth for a 3-D forecast is refused, naming the key.
    let flat = dir.path().join("flat.toml");
    let text = std::fs::read_to_string(scenario).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.contains("depth") && !l.contains("max_pitch"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&flat, text).unwrap();
    let o = crate::asdplan(&[
        "mission",
        scenario,
        "--truth",
        flat.to_str().unwrap(),
        "--budget",
        "2000",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("domain.depth_m"), "{err}");
}

#[test]
fn a_3d_plan_reports_its_gap_to_the_graph_over_depth_layers() {
    // The reference of §19's gap: the lattice on the depth layers, refined; it dives under
    // the surface current as the planner does, and names itself graph3d.
    let dir = tempfile::tempdir().unwrap();
    let scenario = bundled();
    let scenario = scenario.to_str().unwrap();
    let out = dir.path().join("g");
    let o = crate::asdplan(&[
        "plan",
        scenario,
        "--algo",
        "graph",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    let layers = g["settings"]["layers_m"].as_array().unwrap();
    assert_eq!(layers.len(), 11, "{layers:?}");
    assert_eq!(g["settings"]["spacing_cells"], 2.5);
    let lattice = &g["lattice"];
    assert_eq!(
        lattice["depths_m"].as_array().unwrap().len(),
        lattice["points_cells"].as_array().unwrap().len()
    );
    let refined = g["best_cost_s"].as_f64().unwrap();
    assert!(refined <= lattice["time_s"].as_f64().unwrap());
    // Well under the hand-made deep path's 60,709 s of the issue, a third of the surface's.
    assert!(refined < 52_000.0, "{refined}");
    let deepest = (g["refined"]["path"].as_array().unwrap().iter())
        .map(|p| p["z_m"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(deepest > 300.0, "{deepest}");
    assert_eq!(
        g["spline_family"]["control_points_cells"][0]
            .as_array()
            .unwrap()
            .len(),
        3
    );

    let o = crate::asdplan(&["plan", scenario, "--budget", "6000", "--quiet", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let gap = &p["gap"];
    assert_eq!(gap["reference"], "graph3d", "{gap}");
    assert_eq!(gap["reference_time_s"].as_f64(), Some(refined));
    let total = gap["total_pct"].as_f64().unwrap();
    let cost = p["best_cost_s"].as_f64().unwrap();
    assert!(
        (total - 100.0 * (cost - refined) / refined).abs() < 1e-9,
        "{gap}"
    );
    // Seeded from the reference's spline, the plan is near it, not far below.
    assert!(total > -0.5 && total < 1.0, "{gap}");
}

#[test]
fn an_s_coordinate_grid_is_resampled_onto_depths_and_keeps_its_floor() {
    // croco-s (scripts/make_grids.py's `write_croco_s`): a C-grid on CF s-coordinates whose
    // levels follow a floor deepening northwards (h = 60 m + 8 m per km from y = -4 km),
    // u = 0.6 - 0.002 z and v = 0.3 - 0.001 z at every level's own depth. Resampled node by
    // node onto the deepest node's level depths, the current stays linear in depth wherever
    // a node's levels bracket it, so an eastward leg at depth z takes
    // L / (u + sqrt(V^2 - v^2)).
    let toml = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids/croco-s.toml");
    let dir = tempfile::tempdir().unwrap();
    let paths = dir.path().join("p.json");
    // S, D and the control points on one level line at depth z (S's and D's depths are
    // the scenario's: a copy per depth).
    // S and D at `z`, the control points at `zc`.
    let run = |y: f64, z: f64, zc: f64| {
        let s = dir.path().join(format!("s{y}-{z}.toml"));
        let text = std::fs::read_to_string(&toml).unwrap();
        let text = text
            .replace("start = [2.0, 26.0]", &format!("start = [2.0, {y}]"))
            .replace("goal = [38.0, 26.0]", &format!("goal = [38.0, {y}]"))
            .replace("start_depth_m = 100.0", &format!("start_depth_m = {z}"))
            .replace("goal_depth_m = 100.0", &format!("goal_depth_m = {z}"))
            .replace(
                "file = \"croco-s.nc\"",
                &format!("file = {:?}", toml.with_file_name("croco-s.nc")),
            );
        std::fs::write(&s, text).unwrap();
        std::fs::write(
            &paths,
            format!("{{\"paths\": [[[9.2, {y}, {zc}], [16.4, {y}, {zc}], [23.6, {y}, {zc}], [30.8, {y}, {zc}]]]}}"),
        )
        .unwrap();
        crate::asdplan(&["eval", s.to_str().unwrap(), paths.to_str().unwrap()])
    };
    let level = |y: f64, z: f64, zc: f64| {
        let o = run(y, z, zc);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["results"][0].clone()
    };
    // In the north (h 284-316 m about y = 26 km) at 50, 100 and 200 m; in the south (h
    // 124-156 m about y = 6 km, the deepest levels at 116-145 m) at 90 m.
    for (y, z) in [(26.0, 50.0), (26.0, 100.0), (26.0, 200.0), (6.0, 90.0)] {
        let (u, w) = (0.6 - 0.002 * z, 0.3 - 0.001 * z);
        let want = 36_000.0 / (u + (1.5f64 * 1.5 - w * w).sqrt());
        let r = level(y, z, z);
        let got = r["cost_s"].as_f64().unwrap_or(f64::NAN);
        assert!(
            (got - want).abs() < 1e-9 * want,
            "y {y} z {z}: {got} vs {want}: {r}"
        );
    }
    // At 110 m in the south the floor is met: it rounds up to the fixed depth above the
    // nodes' own deepest levels (100 m, the deepest node's second level). A path diving
    // there from S and D at 90 m fails by land; S itself there is refused, exit 2.
    assert_eq!(level(6.0, 90.0, 110.0)["reason"], "land");
    let o = run(6.0, 110.0, 110.0);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("mission.start") && err.contains("[2.00, 6.00] cells at 110 m"),
        "{err}"
    );
    // An s-coordinate without its bathymetry is named, exit 2.
    let bad = dir.path().join("bad.toml");
    let nc = toml.with_file_name("bad/croco_s_no_h.nc");
    let text = std::fs::read_to_string(&toml).unwrap().replace(
        "file = \"croco-s.nc\"",
        &format!("file = {:?}", nc.to_str().unwrap()),
    );
    std::fs::write(&bad, text).unwrap();
    let o = crate::asdplan(&["eval", bad.to_str().unwrap(), paths.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("variable `s_rho`") && err.contains("needs the variable `h`"),
        "{err}"
    );
}
