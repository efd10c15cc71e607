//! The `asdplan` binary end to end: outputs, and every kind of bad input (exit 2, a message
//! naming the key, nothing on stdout, no panic).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_asdplan"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(format!("{name}.toml"))
}

fn run<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    bin().args(args).output().expect("runs the binary")
}

/// `run` with arguments of mixed kinds: `&str`, `String`, paths.
macro_rules! asdplan {
    ($($arg:expr),* $(,)?) => {
        run(&[$(std::ffi::OsStr::new(&$arg)),*])
    };
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts the failure contract and that the message mentions every one of `needles`.
fn assert_bad_input(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {err}");
    assert!(o.stdout.is_empty(), "stdout not empty: {:?}", o.stdout);
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks `{n}`: {err}");
    }
}

const GOOD: &str = r#"
name = "t"
[domain]
width = 100.0
height = 100.0
[vehicle]
speed_mps = 5.0
[mission]
start = [1.0, 1.0]
goal = [60.0, 80.0]
[path]
control_points = 2
knots = 100
[[current.vortices]]
center = [30.0, 30.0]
strength = 15.0
radius = 2.0
[[obstacles]]
center = [30.0, 60.0]
sigma = 2.0
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `GOOD` with `from` replaced by `to` (which must occur exactly once).
fn mutate(from: &str, to: &str) -> String {
    assert_eq!(GOOD.matches(from).count(), 1, "{from}");
    GOOD.replace(from, to)
}

fn paths_json(dir: &Path) -> PathBuf {
    write(dir, "paths.json", r#"{"paths": [[[20, 30], [40, 60]]]}"#)
}

#[test]
fn eval_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let paths = write(
        dir.path(),
        "paths.json",
        r#"{"paths": [[[20.67, 27.33], [40.33, 53.67]], [[-30, 30], [40, 60]], [[20.67, 27.33], [40.33, 53.67]]]}"#,
    );
    let open = write(
        dir.path(),
        "open.toml",
        &GOOD.replace("[[obstacles]]\ncenter = [30.0, 60.0]\nsigma = 2.0\n", ""),
    );
    let o = asdplan!("eval", open, paths, "--backend", "cpu");
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 3);
    assert_eq!(r[0]["feasible"], true);
    assert_eq!(r[0]["reason"], serde_json::Value::Null);
    let t = r[0]["travel_time_s"].as_f64().unwrap();
    assert_eq!(r[0]["cost_s"].as_f64().unwrap(), t);
    // About the straight line, 98.6 km at 5 m/s, give or take the vortex.
    assert!((t - 19_720.0).abs() < 1_500.0, "{t}");
    assert_eq!(r[1]["feasible"], false);
    assert_eq!(r[1]["reason"], "out_of_domain");
    assert_eq!(r[1]["cost_s"], serde_json::Value::Null);
    assert!(r[1]["travel_time_s"].as_f64().is_some());
    assert_eq!(r[2], r[0]);

    // --out writes the same JSON atomically and prints nothing.
    let out = dir.path().join("res.json");
    let o2 = asdplan!("eval", open, paths, "--out", out);
    assert!(o2.status.success() && o2.stdout.is_empty());
    assert_eq!(std::fs::read(&out).unwrap(), o.stdout);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn eval_on_a_bundled_scenario_reports_the_collision() {
    let dir = tempfile::tempdir().unwrap();
    let paths = write(
        dir.path(),
        "p.json",
        &format!(
            r#"{{"paths": [[{}]]}}"#,
            (1..=12)
                .map(|j| {
                    let f = j as f64 / 13.0;
                    format!("[{}, {}]", 1.0 + 59.0 * f, 1.0 + 79.0 * f)
                })
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    let o = asdplan!("eval", scenario("paper-fixed"), paths);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["results"][0]["reason"], "collision");
}

#[test]
fn bad_scenario_values_name_their_key() {
    let cases: &[(&str, &str, &[&str])] = &[
        ("width = 100.0", "width = -100.0", &["domain.width", "> 0"]),
        ("width = 100.0", "width = nan", &["domain.width", "finite"]),
        (
            "height = 100.0",
            "height = inf",
            &["domain.height", "finite"],
        ),
        (
            "[domain]\n",
            "[domain]\ncell_size_m = 0.0\n",
            &["domain.cell_size_m"],
        ),
        (
            "[domain]\n",
            "[domain]\ncell_size_m = 1e308\n",
            &["domain.cell_size_m", "100,000 km"],
        ),
        (
            "speed_mps = 5.0",
            "speed_mps = -5.0",
            &["vehicle.speed_mps"],
        ),
        ("speed_mps = 5.0", "speed_mps = 0.0", &["vehicle.speed_mps"]),
        (
            "start = [1.0, 1.0]",
            "start = [-1.0, 1.0]",
            &["mission.start", "inside the domain"],
        ),
        (
            "goal = [60.0, 80.0]",
            "goal = [60.0, 180.0]",
            &["mission.goal", "inside the domain"],
        ),
        (
            "goal = [60.0, 80.0]",
            "goal = [1.0, 1.0]",
            &["mission.goal", "distinct"],
        ),
        (
            "goal = [60.0, 80.0]",
            "goal = [60.0, nan]",
            &["mission.goal[1]", "finite"],
        ),
        (
            "control_points = 2",
            "control_points = 0",
            &["path.control_points", "integer"],
        ),
        ("knots = 100", "knots = -3", &["path.knots"]),
        ("knots = 100", "knots = 2.5", &["path.knots"]),
        (
            "knots = 100",
            "knots = 100\ndegree = 6",
            &["path.degree", "1..=5"],
        ),
        (
            "knots = 100",
            "knots = 100\ndegree = 0",
            &["path.degree", "1..=5"],
        ),
        (
            "knots = 100",
            "knots = 100\ntheta_deg = [90.0, 0.0]",
            &["path.theta_deg", "lower < upper"],
        ),
        (
            "knots = 100",
            "knots = 100\ntheta_deg = [0.0, 400.0]",
            &["path.theta_deg", "360"],
        ),
        (
            "radius = 2.0",
            "radius = 0.0",
            &["current.vortices[0].radius", "> 0"],
        ),
        (
            "strength = 15.0",
            "strength = inf",
            &["current.vortices[0].strength"],
        ),
        (
            "sigma = 2.0",
            "sigma = -1.0",
            &["obstacles[0].sigma", ">= 0"],
        ),
        (
            "sigma = 2.0",
            "sigma = 2.0\ngrowth_mps = -0.1",
            &["obstacles[0].growth_mps", ">= 0"],
        ),
        (
            "sigma = 2.0",
            "sigma = 2.0\nvelocity_mps = [nan, 0.0]",
            &["obstacles[0].velocity_mps[0]"],
        ),
        (
            "center = [30.0, 60.0]",
            "center = [2.0, 2.0]",
            &["obstacles[0].center", "mission.start"],
        ),
        // Unknown, missing and mistyped keys, caught by serde.
        ("height = 100.0", "height = 100.0\nwidht = 3.0", &["widht"]),
        ("speed_mps = 5.0", "speed = 5.0", &["speed"]),
        ("[vehicle]\nspeed_mps = 5.0\n", "", &["vehicle"]),
        (
            "speed_mps = 5.0",
            "speed_mps = \"fast\"",
            &["vehicle.speed_mps"],
        ),
        ("name = \"t\"", "name = \"t\"\n[domain", &["syntax"]),
    ];
    let dir = tempfile::tempdir().unwrap();
    let paths = paths_json(dir.path());
    for (i, (from, to, needles)) in cases.iter().enumerate() {
        let file = write(dir.path(), &format!("bad{i}.toml"), &mutate(from, to));
        let o = asdplan!("eval", file, paths);
        let mut n = needles.to_vec();
        let fname = format!("bad{i}.toml");
        n.push(&fname);
        assert_bad_input(&o, &n);
    }
}

#[test]
fn good_scenario_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "good.toml", GOOD);
    let paths = paths_json(dir.path());
    let o = asdplan!("eval", file, paths);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_paths_files_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(dir.path(), "good.toml", GOOD);
    let cases: &[(&str, &[&str])] = &[
        (
            r#"{"paths": [[[20, 30]]]}"#,
            &["paths[0]", "expected 2 control points"],
        ),
        (
            r#"{"paths": [[[20, 30], [1, 2]], [[20, 30], [1, 2], [3, 4]]]}"#,
            &["paths[1]", "got 3"],
        ),
        (r#"{"paths": [[[20, 30], [1, "x"]]]}"#, &["paths[0][1][1]"]),
        (r#"{"paths": [[[20, 30], [1, 2, 3]]]}"#, &["paths[0][1]"]),
        (r#"{"path": []}"#, &["path"]),
        (r#"{"paths": [[[20, 30], [1, 2]]]"#, &["paths.json"]),
        ("not json", &["paths.json"]),
        (
            r#"{"paths": [[[20, 30], [1e999, 2]]]}"#,
            &["paths[0][1][0]"],
        ),
    ];
    for (text, needles) in cases {
        let p = write(dir.path(), "paths.json", text);
        let o = asdplan!("eval", sc, p);
        assert_bad_input(&o, needles);
    }
}

#[test]
fn missing_files_and_bad_flags_exit_2() {
    let o = run(&["eval", "/nonexistent/s.toml", "/nonexistent/p.json"]);
    assert_bad_input(&o, &["/nonexistent/s.toml", "cannot read"]);
    let o = asdplan!("eval", scenario("paper-open"), "/nonexistent/p.json");
    assert_bad_input(&o, &["/nonexistent/p.json"]);
    let o = run(&["eval"]);
    assert_bad_input(&o, &["SCENARIO"]);
    let o = run(&["bench", "--pop", "0"]);
    assert_bad_input(&o, &["--pop"]);
    let o = run(&["generate", "--obstacle", "1,2"]);
    assert_bad_input(&o, &["--obstacle"]);
}

#[test]
fn failed_eval_leaves_no_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(dir.path(), "good.toml", GOOD);
    let p = write(dir.path(), "paths.json", r#"{"paths": [[[20, 30]]]}"#);
    let out = dir.path().join("out.json");
    let o = asdplan!("eval", sc, p, "--out", out);
    assert_bad_input(&o, &["paths[0]"]);
    assert!(!out.exists());
}

#[test]
fn generate_writes_a_valid_reproducible_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.toml");
    let b = dir.path().join("b.toml");
    for f in [&a, &b] {
        let o = asdplan!(
            "generate",
            "--vortices",
            "7",
            "--seed",
            "42",
            "--obstacle",
            "20,15,2,0.1,0,1",
            "--obstacle",
            "50,50,1",
            "--out",
            f,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let text = std::fs::read_to_string(&a).unwrap();
    assert_eq!(text, std::fs::read_to_string(&b).unwrap());
    assert!(text.contains("seed 42"), "{text}");
    let s = asdplan::Scenario::load(&a).unwrap();
    assert_eq!(s.current.vortices.len(), 7);
    assert_eq!(s.obstacles.len(), 2);
    assert_eq!(s.obstacles[0].velocity_mps, [0.0, 1.0]);
    assert_eq!(s.obstacles[1].growth_mps, 0.0);
    assert!(s.current.vortices.iter().all(|v| v.strength == 15.0
        && v.radius == 2.0
        && (0.0..=100.0).contains(&v.center[0])
        && (0.0..=100.0).contains(&v.center[1])));
    // A different seed moves the vortices.
    let o = run(&["generate", "--vortices", "7", "--seed", "43"]);
    assert!(o.status.success());
    assert_ne!(String::from_utf8(o.stdout).unwrap(), text);
    // An obstacle over the start is refused.
    let o = run(&["generate", "--obstacle", "1,1,1"]);
    assert_bad_input(&o, &["obstacles[0].center"]);
}

#[test]
fn bench_json_has_the_documented_fields() {
    let o = asdplan!(
        "bench",
        "--backend",
        "cpu",
        "--pop",
        "8,16",
        "--reps",
        "1",
        "--json",
        "--scenario",
        scenario("paper-open"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = v["results"].as_array().unwrap();
    assert_eq!(r.len(), 2);
    for (row, pop) in r.iter().zip([8, 16]) {
        assert_eq!(row["backend"], "cpu");
        assert_eq!(row["adapter"], serde_json::Value::Null);
        assert_eq!(row["host_ms_per_generation"], serde_json::Value::Null);
        assert_eq!(row["population"], pop);
        let pps = row["paths_per_s"].as_f64().unwrap();
        let sps = row["segments_per_s"].as_f64().unwrap();
        assert!(pps > 0.0 && (sps / pps - 1153.0).abs() < 1e-6);
    }
}

#[test]
fn plan_writes_every_file_and_its_json_parses() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--preset",
        "paper",
        "--algo",
        "qpso",
        "--scheme",
        "asd",
        "--pop",
        "40",
        "--iters",
        "10",
        "--seed",
        "3",
        "--backend",
        "cpu",
        "--out",
        out,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    // This run finds a feasible path (23,757.6 s), so the summary and the file say so.
    assert!(
        summary.contains("best travel time") && summary.contains("feasible"),
        "{summary}"
    );
    assert!(summary.contains("convergence generation"), "{summary}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(v["settings"]["algorithm"], "qpso");
    assert_eq!(v["settings"]["scheme"], "asd");
    assert_eq!(v["settings"]["seed"], 3);
    assert_eq!(v["settings"]["population"], 40);
    assert_eq!(v["settings"]["scenario"]["name"], "paper-fixed");
    // The hash of the very bytes that were read.
    use sha2::Digest;
    let bytes = std::fs::read(scenario("paper-fixed")).unwrap();
    let want: String = sha2::Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(v["settings"]["scenario"]["sha256"].as_str().unwrap(), want);
    assert_eq!(v["history"].as_array().unwrap().len(), 11);
    assert_eq!(v["best_genes"].as_array().unwrap().len(), 24);
    assert_eq!(v["control_points_cells"].as_array().unwrap().len(), 12);
    let path = v["path"].as_array().unwrap();
    assert_eq!(path.len(), 1154);
    assert_eq!(path[0]["x_m"], 1000.0);
    assert_eq!(path[0]["t_s"], 0.0);
    let best = v["best_cost_s"].as_f64().expect("a feasible best path");
    assert_eq!(v["feasible"], true);
    assert_eq!(path[1153]["t_s"].as_f64().unwrap(), best);
    assert_eq!(v["history"][10]["best_cost_s"].as_f64().unwrap(), best);
    let csv = std::fs::read_to_string(out.join("path.csv")).unwrap();
    assert!(
        csv.starts_with("x_m,y_m,t_s\n1000,1000,0\n"),
        "{}",
        &csv[..40]
    );
    assert_eq!(csv.lines().count(), 1155);
    for f in ["plan.svg", "convergence.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
    let plan_svg = std::fs::read_to_string(out.join("plan.svg")).unwrap();
    assert!(plan_svg.contains("goal D"));
    // The graph baseline's refined path is drawn beside the planner's.
    assert!(plan_svg.contains("graph baseline, refined"));
    // Its three obstacles are fixed: the legend says only what is drawn.
    assert!(
        plan_svg.contains("obstacle (2 sigma disc)") && !plan_svg.contains("moves or grows"),
        "the legend of fixed obstacles"
    );

    // --json prints the same result (wall times aside) and the run is reproducible.
    let o2 = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--preset",
        "paper",
        "--algo",
        "qpso",
        "--pop",
        "40",
        "--iters",
        "10",
        "--seed",
        "3",
        "--json",
    );
    assert!(o2.status.success(), "{}", stderr(&o2));
    let w: serde_json::Value = serde_json::from_slice(&o2.stdout).unwrap();
    assert_eq!(w["best_genes"], v["best_genes"]);
    assert_eq!(w["best_cost_s"], v["best_cost_s"]);
}

#[test]
fn plan_rejects_bad_settings() {
    let sc = scenario("paper-open");
    let sc = sc.to_str().unwrap();
    let o = run(&["plan", sc, "--scheme", "asd", "--per-annulus", "5"]);
    assert_bad_input(&o, &["path.control_points", "divide", "--per-annulus"]);
    let o = run(&["plan", sc, "--pop", "1"]);
    assert_bad_input(&o, &["--pop", "at least 2"]);
    let o = run(&["plan", sc, "--mutation-rate", "1.5"]);
    assert_bad_input(&o, &["--mutation-rate"]);
    let o = run(&["plan", sc, "--algo", "pso"]);
    assert_bad_input(&o, &["pso"]);
    let o = run(&["plan", "/nonexistent.toml"]);
    assert_bad_input(&o, &["/nonexistent.toml"]);
}

/// The summary files of a study folder, for comparisons (wall times differ run to run, so
/// the fitness and convergence columns are what must agree).
fn summary_fitness(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("summary.csv"))
        .unwrap()
        .lines()
        .map(|l| l.split(',').take(9).collect::<Vec<_>>().join(","))
        .collect()
}

fn study(out: &Path, extra: &[&str]) -> Output {
    let sc = scenario("paper-open");
    let mut args = vec![
        "montecarlo",
        sc.to_str().unwrap(),
        "--runs",
        "3",
        "--pop",
        "12",
        "--iters",
        "6",
        "--schemes",
        "cc,asd",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = run(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

#[test]
fn montecarlo_resume_after_an_interruption_gives_the_same_summary() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    study(&whole, &[]);
    let lines = std::fs::read_to_string(whole.join("runs.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 12);
    for f in [
        "summary.md",
        "summary.json",
        "fitness.svg",
        "convergence.svg",
    ] {
        assert!(whole.join(f).exists(), "{f}");
    }
    let header = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    assert!(header.starts_with(asdplan::studies::montecarlo::CSV_HEADER));
    // An interrupted study: five runs done, the sixth torn mid-write.
    let cut = dir.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let kept: Vec<&str> = lines.lines().take(6).collect();
    let torn = format!("{}\n{}", kept[..5].join("\n"), &kept[5][..30]);
    std::fs::write(cut.join("runs.jsonl"), torn).unwrap();
    std::fs::copy(whole.join("study.json"), cut.join("study.json")).unwrap();
    // Without --resume it refuses to touch the folder.
    let o = asdplan!("montecarlo", scenario("paper-open"), "--out", cut);
    assert_bad_input(&o, &["--resume"]);
    // Resuming with other planner settings is refused; the runs would not be one study.
    let o = asdplan!(
        "montecarlo",
        scenario("paper-open"),
        "--runs",
        "3",
        "--pop",
        "13",
        "--iters",
        "6",
        "--schemes",
        "cc,asd",
        "--backend",
        "cpu",
        "--resume",
        "--out",
        cut,
    );
    assert_bad_input(
        &o,
        &["study.json", "other settings", "in the study", "asked now"],
    );
    assert!(!stderr(&o).contains("Some("), "{}", stderr(&o));
    study(&cut, &["--resume"]);
    assert_eq!(
        std::fs::read_to_string(cut.join("runs.jsonl"))
            .unwrap()
            .lines()
            .count(),
        12
    );
    assert_eq!(summary_fitness(&cut), summary_fitness(&whole));
}

#[test]
fn montecarlo_shards_merged_give_the_whole_study() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    study(&whole, &[]);
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    study(&a, &["--shard", "0/2"]);
    study(&b, &["--shard", "1/2"]);
    let merged = dir.path().join("merged");
    let o = asdplan!("montecarlo-merge", b, a, "--out", merged);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary_fitness(&merged), summary_fitness(&whole));
    assert!(merged.join("study.json").exists());
    // A shard run with other settings is not part of this study.
    let c = dir.path().join("c");
    study(&c, &["--shard", "1/2", "--tol", "1e-3", "--no-baseline"]);
    let bad = dir.path().join("bad");
    let o = asdplan!("montecarlo-merge", a, c, "--out", bad);
    assert_bad_input(
        &o,
        &[
            "not shards of one study",
            "stopping rule: window 5, tolerance 0.000001 in",
        ],
    );
    let err = stderr(&o);
    assert!(
        err.contains("tolerance 0.001 in") && !err.contains("StopRule"),
        "{err}"
    );
    assert!(!bad.exists());
    // A shard index out of range is refused before anything is written (the scenario is
    // real, so it is the shard that is at fault).
    let y = dir.path().join("y");
    let o = asdplan!(
        "montecarlo",
        scenario("paper-open"),
        "--shard",
        "2/2",
        "--out",
        y
    );
    assert_bad_input(&o, &["--shard", "2/2"]);
    assert!(!y.exists());
}

#[test]
fn compare_writes_its_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = asdplan!(
        "compare",
        scenario("paper-moving"),
        "--pop",
        "16",
        "--iters",
        "4",
        "--backend",
        "cpu",
        "--out",
        out,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8(o.stdout).unwrap();
    for p in ["GA-FS", "GA-CC", "GA-ASD", "QPSO-FS", "QPSO-CC", "QPSO-ASD"] {
        assert!(table.contains(p), "{table}");
    }
    for f in [
        "ga-paths.svg",
        "ga-convergence.svg",
        "qpso-paths.svg",
        "qpso-convergence.svg",
        "qpso-asd-timed.svg",
        "ga-fs-timed.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap_or_else(|_| panic!("{f}"));
        assert!(svg.starts_with("<svg"), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(v["results"].as_array().unwrap().len(), 6);
    // The graph baseline is one more row, and every result has its gap to it.
    assert!(table.contains("GRAPH"), "{table}");
    let refined = v["baseline"]["refined_time_s"].as_f64().unwrap();
    let mut feasible = 0;
    for r in v["results"].as_array().unwrap() {
        match r["best_cost_s"].as_f64() {
            Some(c) => {
                let g = r["gap"]["total_pct"].as_f64().unwrap();
                assert!((g - 100.0 * (c - refined) / refined).abs() < 1e-9, "{r}");
                feasible += 1;
            }
            // An infeasible result has no gap.
            None => assert!(r["gap"]["total_pct"].is_null(), "{r}"),
        }
    }
    assert!(feasible > 0, "no result to check a gap on");
    assert!(out.join("baseline.json").exists());
}

fn json_file(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .unwrap()
}

#[test]
fn plan_graph_writes_the_baseline_and_both_paths() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g");
    let o = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--algo",
        "graph",
        "--out",
        out,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    for w in ["lattice path", "refined path", "spline family", "margin"] {
        assert!(text.contains(w), "{w}: {text}");
    }
    let v = json_file(&out.join("result.json"));
    assert_eq!(v["settings"]["algorithm"], "graph");
    assert_eq!(v["settings"]["neighbours"], 16);
    let best = v["best_cost_s"].as_f64().unwrap();
    assert_eq!(v["refined"]["time_s"].as_f64().unwrap(), best);
    assert!(v["lattice"]["time_s"].as_f64().unwrap() >= best);
    assert_eq!(v["feasible"], true);
    let fam = v["spline_family"]["time_s"].as_f64().unwrap();
    assert!(fam >= best * (1.0 - 1e-4), "{fam} vs {best}");
    assert_eq!(
        v["spline_family"]["control_points_cells"]
            .as_array()
            .unwrap()
            .len(),
        12
    );
    assert_eq!(v["spline_family"]["path"].as_array().unwrap().len(), 1154);
    let refined_path = v["refined"]["path"].as_array().unwrap();
    assert!(refined_path.len() >= 1154);
    let last = refined_path.last().unwrap();
    assert_eq!(last["t_s"].as_f64().unwrap(), best);
    assert!(!v["obstacles_at_margin"].as_array().unwrap().is_empty());
    for f in ["path.csv", "plan.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("path.csv")).unwrap();
    assert_eq!(csv.lines().count(), refined_path.len() + 1);
}

#[test]
fn plan_reports_its_gap_to_the_graph_baseline() {
    let o = asdplan!(
        "plan",
        scenario("paper-open"),
        "--algo",
        "qpso",
        "--scheme",
        "cc",
        "--pop",
        "20",
        "--iters",
        "5",
        "--backend",
        "cpu",
        "--quiet",
        "--json",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let g = &v["gap"];
    let (best, refined) = (
        v["best_cost_s"].as_f64().unwrap(),
        g["refined_time_s"].as_f64().unwrap(),
    );
    let total = g["total_pct"].as_f64().unwrap();
    assert!((total - 100.0 * (best - refined) / refined).abs() < 1e-9);
    let split = g["family_pct"].as_f64().unwrap() + g["optimizer_pct"].as_f64().unwrap();
    assert!((split - total).abs() < 1e-9, "{g}");
    assert!(total > 0.0, "a 5-iteration run beat the baseline: {g}");
    // --no-gap skips it.
    let o = asdplan!(
        "plan",
        scenario("paper-open"),
        "--pop",
        "10",
        "--iters",
        "1",
        "--backend",
        "cpu",
        "--quiet",
        "--json",
        "--no-gap",
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("gap").is_none());
}

#[test]
fn bad_graph_settings_exit_2() {
    let sc = scenario("paper-open");
    for (flag, value, needle) in [
        ("--neighbours", "12", "--neighbours"),
        ("--spacing", "0", "--spacing"),
        ("--spacing", "NaN", "--spacing"),
        ("--legs", "1", "--legs"),
    ] {
        for algo in ["graph", "ga"] {
            let o = asdplan!("plan", sc, "--algo", algo, flag, value, "--quiet");
            assert_bad_input(&o, &[needle]);
        }
    }
}

#[test]
fn montecarlo_gap_columns_and_no_baseline() {
    let dir = tempfile::tempdir().unwrap();
    let with = dir.path().join("with");
    study(&with, &[]);
    let b = json_file(&with.join("baseline.json"));
    let refined = b["best_cost_s"].as_f64().unwrap();
    let csv = std::fs::read_to_string(with.join("summary.csv")).unwrap();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let mean: f64 = f[3].parse().unwrap();
        let gap: f64 = f[11].parse().unwrap();
        assert!(
            (gap - 100.0 * (mean - refined) / refined).abs() < 1e-6,
            "{line}"
        );
    }
    assert!(
        std::fs::read_to_string(with.join("summary.md"))
            .unwrap()
            .contains("GRAPH")
    );
    let without = dir.path().join("without");
    study(&without, &["--no-baseline"]);
    assert!(!without.join("baseline.json").exists());
    let csv = std::fs::read_to_string(without.join("summary.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().ends_with(",,,,"), "{csv}");
}

/// Every row's gap to `T*` (mean, sample std) from the study's own runs, by hand.
fn gaps_to(t_star: f64, dir: &Path) -> Vec<(String, f64, f64)> {
    let mut by: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for line in std::fs::read_to_string(dir.join("runs.jsonl"))
        .unwrap()
        .lines()
    {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let key = format!(
            "{},{}",
            r["algorithm"].as_str().unwrap(),
            r["scheme"].as_str().unwrap()
        );
        let c = r["best_cost_s"].as_f64().unwrap();
        by.entry(key)
            .or_default()
            .push(100.0 * (c - t_star) / t_star);
    }
    by.into_iter()
        .map(|(k, g)| {
            let n = g.len() as f64;
            let mean = g.iter().sum::<f64>() / n;
            let var = g.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (k, mean, var.sqrt())
        })
        .collect()
}

#[test]
fn montecarlo_measures_against_the_level_set_once_and_keeps_it_across_resume_and_merge() {
    let dir = tempfile::tempdir().unwrap();
    let with = ["--reference", "levelset", "--resolution", "2"];
    let whole = dir.path().join("whole");
    let o = study(&whole, &with);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("level set: T* ") && text.contains("gap % to T*"),
        "{text}"
    );
    let l = json_file(&whole.join("levelset.json"));
    let t_star = l["best_cost_s"].as_f64().unwrap();
    assert_eq!(l["resolution"], 2.0);
    // The graph baseline stays, as in compare; its own gap to T* is in summary.md.
    assert!(whole.join("baseline.json").exists());
    let csv = std::fs::read_to_string(whole.join("summary.csv")).unwrap();
    let expected = gaps_to(t_star, &whole);
    assert_eq!(csv.lines().count(), 1 + expected.len());
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let key = format!("{},{}", f[0], f[1]);
        let (_, mean, std) = expected.iter().find(|e| e.0 == key).unwrap();
        let (m, sd): (f64, f64) = (f[15].parse().unwrap(), f[16].parse().unwrap());
        assert!(
            (m - mean).abs() < 1e-9 && (sd - std).abs() < 1e-9,
            "{line} vs {mean} {std}"
        );
        assert!(m > 0.0, "a short study is above T*: {line}");
    }
    let summary = json_file(&whole.join("summary.json"));
    assert_eq!(summary["levelset"]["t_star_s"].as_f64(), Some(t_star));
    for row in summary["rows"].as_array().unwrap() {
        assert_eq!(row["below_levelset_runs"], 0, "{row}");
    }
    let md = std::fs::read_to_string(whole.join("summary.md")).unwrap();
    assert!(
        md.contains("LEVEL SET (T*, deterministic)") && md.contains("none is"),
        "{md}"
    );
    // Resumed: T* is read back, not solved again (the file, its wall time too, is unchanged).
    let cut = dir.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let lines = std::fs::read_to_string(whole.join("runs.jsonl")).unwrap();
    let kept: Vec<&str> = lines.lines().take(5).collect();
    std::fs::write(cut.join("runs.jsonl"), kept.join("\n") + "\n").unwrap();
    for f in ["study.json", "baseline.json", "levelset.json"] {
        std::fs::copy(whole.join(f), cut.join(f)).unwrap();
    }
    let o = asdplan!(
        "montecarlo",
        scenario("paper-open"),
        "--runs",
        "3",
        "--pop",
        "12",
        "--iters",
        "6",
        "--schemes",
        "cc,asd",
        "--backend",
        "cpu",
        "--resume",
        "--out",
        &cut,
        "--reference",
        "levelset",
        "--resolution",
        "1",
    );
    assert_bad_input(
        &o,
        &["levelset.json", "solved at 2 cells", "--resolution 2"],
    );
    let mut resumed = with.to_vec();
    resumed.push("--resume");
    study(&cut, &resumed);
    assert_eq!(
        std::fs::read(cut.join("levelset.json")).unwrap(),
        std::fs::read(whole.join("levelset.json")).unwrap()
    );
    let columns = |d: &Path| -> Vec<String> {
        let csv = std::fs::read_to_string(d.join("summary.csv")).unwrap();
        csv.lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{} {}", f[..9].join(","), f[11..].join(","))
            })
            .collect()
    };
    assert_eq!(columns(&cut), columns(&whole));
    // Shards each solve T* (deterministic) and the merge keeps it: the whole study's summary.
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    study(&a, &[&with[..], &["--shard", "0/2"]].concat());
    study(&b, &[&with[..], &["--shard", "1/2"]].concat());
    let merged = dir.path().join("merged");
    let o = asdplan!("montecarlo-merge", b, a, "--out", merged);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(merged.join("levelset.json").exists());
    assert_eq!(columns(&merged), columns(&whole));
    // A shard whose T* was solved at another resolution is not part of this study.
    let c = dir.path().join("c");
    study(
        &c,
        &[
            "--shard",
            "1/2",
            "--reference",
            "levelset",
            "--resolution",
            "4",
        ],
    );
    let o = asdplan!("montecarlo-merge", a, c, "--out", dir.path().join("bad"));
    assert_bad_input(
        &o,
        &[
            "level set references",
            "solved at 4 cells here, 2 cells there",
        ],
    );
    // The level set's flags belong to --reference levelset.
    let o = asdplan!("montecarlo", scenario("paper-open"), "--resolution", "2");
    assert_bad_input(&o, &["--resolution", "--reference levelset"]);
}

#[test]
fn no_baseline_route_is_a_warning_for_planners_and_an_error_for_graph() {
    // The goal lies inside an obstacle: no path reaches it.
    let dir = tempfile::tempdir().unwrap();
    let sc = write(
        dir.path(),
        "walled.toml",
        &mutate("center = [30.0, 60.0]", "center = [60.0, 80.0]"),
    );
    let o = asdplan!(
        "plan",
        sc,
        "--pop",
        "10",
        "--iters",
        "2",
        "--backend",
        "cpu",
        "--quiet",
        "--json",
    );
    // One rule for every planner (issue #15): no feasible path is exit code 3, with the
    // result printed all the same.
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no gap is reported"), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("gap").is_none());
    assert_eq!(v["feasible"], false);
    let o = asdplan!("plan", sc, "--algo", "graph");
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("no path from S to D"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn montecarlo_and_compare_take_the_planner_flags() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario("paper-open");
    for cmd in ["montecarlo", "compare"] {
        let out = dir.path().join(cmd);
        let o = asdplan!(cmd, sc, "--mutation-rate", "2", "--out", out);
        assert_bad_input(&o, &["--mutation-rate", "[0, 1]"]);
        assert!(!out.exists(), "{cmd} left {}", out.display());
    }
    // A study with rank selection and a narrower stopping window runs.
    let out = dir.path().join("rank");
    study(
        &out,
        &[
            "--algos",
            "ga",
            "--selection",
            "rank",
            "--window",
            "3",
            "--no-baseline",
        ],
    );
    let lines = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 6);
}

#[test]
fn completions_are_printed_for_each_shell() {
    for shell in ["bash", "zsh", "fish"] {
        let o = run(&["completions", shell]);
        assert!(o.status.success(), "{shell}: {}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(
            text.contains("asdplan") && text.contains("montecarlo"),
            "{shell}"
        );
        assert!(text.contains("budget"), "{shell}: plan's flags are listed");
    }
    assert_eq!(run(&["completions", "nosuchshell"]).status.code(), Some(2));
}

#[test]
fn no_mesa_runtime_dir_noise_without_xdg_runtime_dir() {
    let dir = tempfile::tempdir().unwrap();
    let paths = paths_json(dir.path());
    let sc = write(dir.path(), "s.toml", GOOD);
    let o = bin()
        .env_remove("XDG_RUNTIME_DIR")
        .args(["eval"])
        .arg(sc)
        .arg(&paths)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("XDG_RUNTIME_DIR"), "{}", stderr(&o));
}

#[test]
fn a_goal_inside_an_obstacle_is_warned_of_before_planning() {
    let dir = tempfile::tempdir().unwrap();
    let sc = write(
        dir.path(),
        "g.toml",
        &mutate("center = [30.0, 60.0]", "center = [60.0, 80.0]"),
    );
    let o = asdplan!(
        "plan", sc, "--preset", "paper", "--pop", "4", "--iters", "1", "--no-gap"
    );
    // It plans all the same (and finds nothing feasible: exit code 3).
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("mission.goal lies inside obstacle(s) [0]"),
        "{}",
        stderr(&o)
    );
    // Elsewhere, no warning.
    let good = write(dir.path(), "ok.toml", GOOD);
    let o = asdplan!(
        "plan", good, "--preset", "paper", "--pop", "4", "--iters", "1", "--no-gap"
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

#[test]
fn flags_that_do_not_apply_are_named() {
    let o = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--algo",
        "graph",
        "--scheme",
        "fs",
        "--pop",
        "5",
        "--spacing",
        "2",
        "--clearance",
        "50"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("it ignores --scheme, --pop, --clearance"),
        "{}",
        stderr(&o)
    );
    // The level set ignores the same, --migrate-every among them.
    let o = asdplan!(
        "plan",
        scenario("paper-open"),
        "--algo",
        "levelset",
        "--resolution",
        "4",
        "--migrate-every",
        "3",
        "--quiet"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("least time itself; it ignores --migrate-every"),
        "{}",
        stderr(&o)
    );
    // --init baseline cannot run without the baseline.
    let o = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--init",
        "baseline",
        "--no-baseline"
    );
    assert_bad_input(&o, &["--init baseline", "--no-baseline"]);
}

#[test]
fn no_feasible_path_is_exit_code_3_for_every_planner() {
    // A current of 20 m/s eastward against a 5 m/s vehicle: no heading makes the northing
    // the goal needs before the domain's east edge.
    let dir = tempfile::tempdir().unwrap();
    let sc = write(
        dir.path(),
        "strong.toml",
        &GOOD.replace("[current]", "").replace(
            "[[current.vortices]]",
            "[current]\nbackground_mps = [20.0, 0.0]\n[[current.vortices]]",
        ),
    );
    let out = dir.path().join("run");
    for args in [
        vec![
            "--preset",
            "paper",
            "--pop",
            "6",
            "--iters",
            "2",
            "--no-baseline",
        ],
        vec!["--budget", "400", "--no-baseline"],
        vec!["--algo", "graph", "--spacing", "2"],
    ] {
        let o = bin()
            .arg("plan")
            .arg(&sc)
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("no feasible path"),
            "{args:?}: {}",
            stderr(&o)
        );
        assert!(!stderr(&o).contains("panicked"));
    }
    // The planners' result is written all the same.
    assert!(out.join("result.json").exists());
}

#[test]
fn plan_runs_cmaes_and_checks_its_step() {
    let sc = scenario("paper-open");
    let sc = sc.to_str().unwrap();
    let o = run(&[
        "plan",
        sc,
        "--algo",
        "cmaes",
        "--scheme",
        "asd",
        "--no-baseline",
        "--init",
        "random",
        "--budget",
        "6000",
        "--json",
        "--backend",
        "cpu",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["settings"]["algorithm"], "cmaes", "{}", r["settings"]);
    assert_eq!(r["settings"]["sigma0"], 0.3);
    assert_eq!(r["feasible"], true);
    // Within 1 % of the straight line's l / V on open water (this scenario's floor is
    // 19,721 s, 2 % above it: the current).
    let t = r["best_cost_s"].as_f64().unwrap();
    assert!(t < 19_721.0 * 1.01, "{t}");
    assert!(r["evaluations"].as_u64().unwrap() <= 6000 + 50);
    let o = run(&[
        "plan",
        sc,
        "--algo",
        "cmaes",
        "--sigma0",
        "0",
        "--no-baseline",
    ]);
    assert_bad_input(&o, &["sigma0", "(0, 1]"]);
}

#[test]
fn plan_prints_how_many_candidates_it_polished() {
    // The preset names the most it may polish; the summary says what it did, as
    // result.json does.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = asdplan!(
        "plan",
        scenario("paper-open"),
        "--budget",
        "8000",
        "--no-baseline",
        "--init",
        "random",
        "--backend",
        "cpu",
        "--out",
        out,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // The preset's line is said on stderr, before the search.
    assert!(
        stderr(&o).contains("up to the 8 best distinct"),
        "{}",
        stderr(&o)
    );
    let summary = String::from_utf8(o.stdout).unwrap();
    let v = json_file(&out.join("result.json"));
    let k = v["search"]["polished_candidates"].as_u64().unwrap();
    assert!(k >= 1, "{}", v["search"]);
    let said = if k == 1 {
        "; 1 candidate polished at the end".to_string()
    } else {
        format!("; {k} candidates polished at the end")
    };
    assert!(summary.contains(&said), "{said:?} in {summary}");
}

#[test]
fn the_auto_preset_says_what_it_chose_and_what_it_was_asked_to_run() {
    let line = |extra: &[&str]| {
        let mut args = vec![
            "plan".to_string(),
            scenario("paper-fixed").display().to_string(),
        ];
        args.extend(
            [
                "--budget",
                "2000",
                "--no-baseline",
                "--backend",
                "cpu",
                "--quiet",
            ]
            .iter()
            .chain(extra)
            .map(|s| s.to_string()),
        );
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = String::from_utf8(o.stdout).unwrap();
        out.lines().next().unwrap_or_default().to_string()
    };
    let chosen = line(&[]);
    assert!(
        chosen.starts_with("preset auto chose QPSO-ASD, "),
        "{chosen}"
    );
    let asked = line(&["--algo", "ga", "--scheme", "cc"]);
    assert!(
        asked.starts_with("preset auto ran GA-CC as asked, "),
        "{asked}"
    );
    let half = line(&["--algo", "ga"]);
    assert!(
        half.starts_with("preset auto ran GA-ASD (the optimizer as asked, its own scheme), "),
        "{half}"
    );
    // Without --quiet the choice is said on stderr before the search runs, not again after.
    let path = scenario("paper-fixed");
    let o = asdplan!(
        "plan",
        path.to_str().unwrap(),
        "--budget",
        "2000",
        "--no-baseline"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("asdplan: preset auto chose QPSO-ASD, "),
        "{}",
        stderr(&o)
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains("preset auto"));
}

/// `--clearance METRES`: the search keeps that room around every disc, the answer is judged
/// on the discs as they are by the f64 CPU evaluator, and `result.json` says both.
#[test]
fn plan_keeps_its_clearance_and_says_the_cpu_confirmed_the_answer() {
    let path = scenario("paper-fixed");
    let p = path.to_str().unwrap();
    let o = asdplan!(
        "plan",
        p,
        "--budget",
        "3000",
        "--no-baseline",
        "--clearance",
        "400",
        "--json"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["confirmation"];
    assert_eq!(c["confirmed_on"], "cpu (f64)", "{v}");
    assert!(c["searched_on"].as_str().unwrap().starts_with("cpu"), "{c}");
    assert_eq!(c["search_best_confirmed"], true);
    assert_eq!(c["clearance_cells"], 0.4);
    // 400 m of room: the path is still clear of discs 0.39 cells wider in radius.
    let cps: Vec<f64> = v["control_points_cells"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    let mut wider = asdplan::Scenario::load(&path).unwrap();
    for o in &mut wider.obstacles {
        o.sigma += 0.39 / 2.0;
    }
    let e = asdplan::CpuEvaluator::new(&wider).trace(&cps).evaluation;
    assert!(e.feasible(), "{:?}", e.failure);
    assert_bad_input(
        &asdplan!("plan", p, "--budget", "3000", "--clearance=-1"),
        &["--clearance", "metres >= 0"],
    );
}

#[test]
fn plan_algo_levelset_writes_t_star_its_error_and_the_optimal_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ls");
    let file = root().join("tests/data/grids/tide-uniform.toml");
    let o = asdplan!(
        "plan",
        file,
        "--algo",
        "levelset",
        "--resolution",
        "2",
        "--backend",
        "cpu",
        "--out",
        out,
        "--quiet"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("least time T*:") && text.contains("error estimate"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(v["settings"]["algorithm"], "levelset");
    assert_eq!(v["resolution"], 2.0);
    assert_eq!(v["feasible"], true);
    let t = v["best_cost_s"].as_f64().unwrap();
    assert!(v["error_estimate_s"].as_f64().unwrap() >= 0.0);
    let path = v["path"].as_array().unwrap();
    assert_eq!(path[0]["t_s"], 0.0);
    assert_eq!(path[0]["x_m"], 1000.0);
    assert_eq!(path.last().unwrap()["t_s"].as_f64().unwrap(), t);
    assert_eq!(path.last().unwrap()["y_m"], 80_000.0);
    // The path timed by the evaluator and refined: feasible, near T* in a uniform tide
    // (where T* is exact to 1e-4), and said in the text.
    let c = &v["confirmed"];
    let (tracked, refined) = (
        c["tracked_time_s"].as_f64().unwrap(),
        c["refined_time_s"].as_f64().unwrap(),
    );
    assert!(
        refined <= tracked && ((refined - t) / t).abs() < 1e-3,
        "{c}"
    );
    let gap = c["refined_gap_pct"].as_f64().unwrap();
    assert!((gap - 100.0 * (refined - t) / t).abs() < 1e-9, "{c}");
    assert!(text.contains("the path timed by the evaluator:"), "{text}");
    for name in ["path.csv", "arrival.csv", "plan.svg"] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let svg = std::fs::read_to_string(out.join("plan.svg")).unwrap();
    assert!(
        svg.contains("reachable front every"),
        "the fronts are keyed"
    );
    // --json prints the same record.
    let o = asdplan!(
        "plan",
        file,
        "--algo",
        "levelset",
        "--resolution",
        "2",
        "--json"
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["best_cost_s"].as_f64().unwrap(), t);
}

#[test]
fn plan_algo_levelset_exits_3_when_no_front_reaches_the_goal_and_2_on_bad_settings() {
    let o = asdplan!(
        "plan",
        scenario("paper-fixed"),
        "--algo",
        "levelset",
        "--resolution",
        "2",
        "--max-time",
        "600"
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("--max-time"), "{}", stderr(&o));
    for (flag, value) in [
        ("--resolution", "0"),
        ("--resolution", "nan"),
        ("--max-time", "-1"),
    ] {
        let arg = format!("{flag}={value}");
        let o = asdplan!("plan", scenario("paper-fixed"), "--algo", "levelset", arg);
        assert_bad_input(&o, &[flag]);
    }
    // The level set's flags mean nothing to a search measured against the graph.
    let o = asdplan!("plan", scenario("paper-fixed"), "--resolution", "1");
    assert_bad_input(&o, &["--resolution", "--reference levelset"]);
}

#[test]
fn plan_reference_levelset_measures_the_gap_against_t_star() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    let o = asdplan!(
        "plan",
        scenario("paper-moving"),
        "--budget",
        "3000",
        "--reference",
        "levelset",
        "--resolution",
        "1",
        "--backend",
        "cpu",
        "--out",
        out,
        "--quiet"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("gap to the level set's T*"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let g = &v["gap"];
    assert_eq!(g["reference"], "levelset");
    let (t, e) = (
        g["reference_time_s"].as_f64().unwrap(),
        g["error_estimate_s"].as_f64().unwrap(),
    );
    let cost = v["best_cost_s"].as_f64().unwrap();
    assert!((g["total_pct"].as_f64().unwrap() - 100.0 * (cost - t) / t).abs() < 1e-9);
    // A feasible path is no faster than the least time, up to its error.
    assert!(cost >= t - e, "{cost} vs T* {t} +- {e}");
    // --reference none: no gap at all; graph (the default) names itself.
    let o = asdplan!(
        "plan",
        scenario("paper-moving"),
        "--budget",
        "2000",
        "--reference",
        "none",
        "--json"
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j.get("gap").is_none());
    // auto (the default): the level set where obstacles move, the graph where nothing
    // changes; graph when asked for, whatever the scenario.
    for (name, reference, want) in [
        ("paper-moving", "auto", "levelset"),
        ("paper-fixed", "auto", "graph"),
        ("paper-moving", "graph", "graph"),
    ] {
        let o = asdplan!(
            "plan",
            scenario(name),
            "--budget",
            "2000",
            "--reference",
            reference,
            "--json"
        );
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["gap"]["reference"], want, "{name} {reference}");
    }
}

#[test]
fn bench_algo_levelset_reports_t_star_per_backend() {
    let file = root().join("tests/data/grids/tide-uniform.toml");
    let o = asdplan!(
        "bench",
        "--algo",
        "levelset",
        "--scenario",
        file,
        "--backend",
        "cpu",
        "--resolution",
        "4",
        "--reps",
        "1",
        "--json"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["levelset"][0];
    assert_eq!(r["backend"], "cpu");
    assert!(
        r["t_star_s"].as_f64().unwrap() > 20_000.0 && r["median_wall_s"].as_f64().unwrap() > 0.0
    );
    let o = asdplan!("bench", "--resolution", "1");
    assert_bad_input(&o, &["--resolution", "--algo levelset"]);
}

#[test]
fn compare_reference_levelset_measures_every_row_against_t_star() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = asdplan!(
        "compare",
        scenario("paper-moving"),
        "--pop",
        "16",
        "--iters",
        "4",
        "--backend",
        "cpu",
        "--reference",
        "levelset",
        "--resolution",
        "2",
        "--out",
        out,
        "--json"
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = v["levelset"]["t_star_s"].as_f64().unwrap();
    assert!(v["levelset"]["error_estimate_s"].as_f64().unwrap() >= 0.0);
    for r in v["results"].as_array().unwrap() {
        if let Some(c) = r["best_cost_s"].as_f64() {
            let g = r["gap_levelset_pct"].as_f64().unwrap();
            assert!((g - 100.0 * (c - t) / t).abs() < 1e-9, "{r}");
        }
    }
    let o = asdplan!(
        "compare",
        scenario("paper-moving"),
        "--pop",
        "16",
        "--iters",
        "4",
        "--backend",
        "cpu",
        "--reference",
        "levelset",
        "--resolution",
        "2",
        "--out",
        dir.path().join("c2")
    );
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains("LEVELSET") && table.contains("gap to the level set's T*"),
        "{table}"
    );
}

#[test]
fn current_gives_the_lamb_vortex_and_background_of_model_2_at_each_point() {
    // One vortex (eta 15, zeta 2 cells) at (50, 50) and a background of 0.1 m/s east: at
    // (53, 54), r^2 = 25, f = eta / (2 pi r^2) (1 - exp(-r^2 / zeta^2)), u = 0.1 - f dy,
    // v = f dx (MODEL.md §2), by hand.
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    std::fs::write(
        &s,
        "name = \"one-vortex\"\n[domain]\nwidth = 100.0\nheight = 100.0\n\
         [vehicle]\nspeed_mps = 5.0\n[mission]\nstart = [1.0, 1.0]\ngoal = [99.0, 99.0]\n\
         [path]\ncontrol_points = 4\nknots = 100\n\
         [current]\nbackground_mps = [0.1, 0.0]\n\
         [[current.vortices]]\ncenter = [50.0, 50.0]\nstrength = 15.0\nradius = 2.0\n",
    )
    .unwrap();
    let p = dir.path().join("p.json");
    std::fs::write(
        &p,
        r#"{"points": [[53, 54, 0], [53, 54, 7200], [-1, 5, 0]]}"#,
    )
    .unwrap();
    let o = run(&["current", s.to_str().unwrap(), p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let f = 15.0 / (2.0 * std::f64::consts::PI * 25.0) * (1.0 - (-25.0f64 / 4.0).exp());
    for k in 0..2 {
        let sample = &v["samples"][k];
        let (u, w) = (
            sample["u_mps"].as_f64().unwrap(),
            sample["v_mps"].as_f64().unwrap(),
        );
        assert!(
            (u - (0.1 - 4.0 * f)).abs() < 1e-12 && (w - 3.0 * f).abs() < 1e-12,
            "{sample}"
        );
    }
    assert_eq!(v["samples"][2]["reason"], "out_of_domain");
    // A point of two numbers: exit 2 naming the file and the key.
    std::fs::write(&p, r#"{"points": [[53, 54]]}"#).unwrap();
    let o = run(&["current", s.to_str().unwrap(), p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("p.json") && err.contains("points[0]") && !err.contains("panicked"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
}
