//! Gridded, time-varying currents from NetCDF (MODEL.md §15): the evaluator against an
//! independent implementation (`scripts/grid_reference.py`, netCDF4-python and Cox-de Boor),
//! and every validation rule as an exit-2 error naming its key.

use crate::asdplan;
use crate::testkit;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use asdplan::Scenario;
use asdplan::evaluation::cpu::CpuEvaluator;

use crate::grids::{CURVILINEAR, FIXTURES, data, evaluate, load};

#[test]
fn cpu_eval_matches_the_independent_reference_to_1e_9() {
    for name in FIXTURES.iter().chain(&CURVILINEAR) {
        let (s, cps, n) = load(name);
        let got = evaluate(&mut CpuEvaluator::new(&s), &cps, n);
        let text = std::fs::read_to_string(data(&format!("{name}.expected.json"))).unwrap();
        let want: serde_json::Value = serde_json::from_str(&text).unwrap();
        let want = want["results"].as_array().unwrap();
        assert_eq!(want.len(), n);
        let mut feasible = 0;
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            let reason = w["reason"].as_str();
            assert_eq!(g.failure.map(|f| f.as_str()), reason, "{name} path {i}");
            match (g.travel_time_s, w["travel_time_s"].as_f64()) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-9 * b, "{name} {i}: {a} vs {b}"),
                (None, None) => {}
                other => panic!("{name} path {i}: travel times {other:?}"),
            }
            feasible += usize::from(g.feasible());
        }
        // The fixtures are built so that both kinds occur, land included where there is land.
        assert!(
            feasible > n / 2 && feasible < n,
            "{name}: {feasible} of {n} feasible"
        );
    }
    let reasons: Vec<String> = FIXTURES
        .iter()
        .chain(&CURVILINEAR)
        .flat_map(|name| {
            let text = std::fs::read_to_string(data(&format!("{name}.expected.json"))).unwrap();
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            v["results"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(|r| r["reason"].as_str().map(str::to_owned))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(
        reasons.iter().any(|r| r == "land"),
        "no fixture path crosses land"
    );
}

#[test]
fn curvilinear_and_c_grid_fixtures_exercise_what_they_claim() {
    let c = Scenario::load(&data("curvilinear.toml")).unwrap();
    let g = c.current.grid.as_ref().unwrap();
    let curvi = g.curvilinear.as_ref().unwrap();
    assert!(g.origin.geographic && !g.origin.rotated && g.frames() == 3);
    assert_eq!(
        (g.origin.u_variable.as_str(), curvi.nx * curvi.ny),
        ("uo", g.nx() * g.ny())
    );
    // The window keeps only the cells that meet the domain (the file has 30 x 28 nodes).
    assert!(curvi.nx * curvi.ny < 30 * 28, "{} x {}", curvi.nx, curvi.ny);
    let r = Scenario::load(&data("croco.toml")).unwrap();
    let h = r.current.grid.as_ref().unwrap();
    assert!(h.curvilinear.is_some() && h.origin.rotated && !h.origin.dated);
    assert!(
        h.land.iter().any(|&l| l) && h.times_s[0] == -1200.0,
        "{:?}",
        h.times_s
    );
    // depth_index 0 is the surface, the last s_rho: the file's velocities there are 1.0 x
    // the field (0.5, 0.75, 1.0 bottom to top), so at a node away from land and the ring the
    // speed is the field's (checked against the field at that node, frame 0).
    let bottom_toml = std::fs::read_to_string(data("croco.toml"))
        .unwrap()
        .replace("depth_index = 0", "depth_index = 2")
        .replace(
            "\"croco.nc\"",
            &format!("{:?}", data("croco.nc").display().to_string()),
        );
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.toml"), bottom_toml).unwrap();
    let bottom = Scenario::load(&dir.path().join("b.toml")).unwrap();
    let b = bottom.current.grid.as_ref().unwrap();
    let n = h.u.iter().position(|&x| x.abs() > 0.05).unwrap();
    assert!(
        (b.u[n] / h.u[n] - 0.5).abs() < 1e-6,
        "{} vs {}",
        b.u[n],
        h.u[n]
    );
}

#[test]
fn curvilinear_files_that_cannot_be_used_are_exit_2_errors() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(data("croco.toml")).unwrap();
    let with = |f: &str| {
        base.replace(
            "\"croco.nc\"",
            &format!("{:?}", data(f).display().to_string()),
        )
    };
    // grid-info names the layout and what the reader does with the components.
    let o = asdplan(&["grid-info", data("croco.nc").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("C-grid") && text.contains("by `angle`"),
        "{text}"
    );
    let o = asdplan(&["grid-info", data("curvilinear.nc").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("curvilinear") && text.contains("`nav_lat`"),
        "{text}"
    );
    let o = eval_scenario(dir.path(), &with("bad/croco_fold.nc"));
    assert_bad(&o, &["variable `lon_rho`", "(xi 10, eta 9)", "folds"]);
    let o = eval_scenario(dir.path(), &with("bad/croco_shape.nc"));
    assert_bad(&o, &["current.grid.v", "(eta_v, xi_v) = 25 x 27", "C-grid"]);
    let o = eval_scenario(
        dir.path(),
        &with("croco.nc").replace("width = 40.0", "width = 400.0"),
    );
    assert_bad(&o, &["variable `lon_rho`", "does not cover the domain"]);
    let o = eval_scenario(
        dir.path(),
        &with("croco.nc").replace("depth_index = 0", "depth_index = 3"),
    );
    assert_bad(&o, &["current.grid.depth_index", "`s_rho` has 3 levels"]);
}

#[test]
fn the_fixtures_exercise_what_they_claim() {
    let cmems = Scenario::load(&data("cmems.toml")).unwrap();
    let g = cmems.current.grid.as_ref().unwrap();
    assert!(g.origin.geographic && !g.is_steady() && g.frames() == 4);
    assert_eq!(g.origin.u_variable, "uo");
    // Start is 00:30, the first frame 00:00: frame times are relative to the start.
    assert_eq!(g.times_s[0], -1800.0);
    let hycom = Scenario::load(&data("hycom.toml")).unwrap();
    let h = hycom.current.grid.as_ref().unwrap();
    // 0..360 longitudes about an origin at -75: the axis lands on the domain.
    assert!(
        h.xs[0] <= 0.0 && h.xs[h.nx() - 1] >= 30.0,
        "{:?}",
        &h.xs[..3]
    );
    assert!(h.land.iter().any(|&l| l) && h.times_s[0] == 0.0);
    let p = Scenario::load(&data("projected.toml")).unwrap();
    let q = p.current.grid.as_ref().unwrap();
    assert!(!q.origin.geographic && q.ys.windows(2).all(|w| w[1] > w[0]));
    // cm/s: the file's 100 * 0.6 sin(...) values are read as m/s.
    assert!(q.peak_speed_mps() < 1.5 && q.peak_speed_mps() > 0.3);
    // The hash of the NetCDF file is kept for results.
    assert_eq!(q.origin.sha256.len(), 64);
}

// ---- bad input: exit 2, the scenario file and the key named, no panic ----

fn eval_scenario(dir: &Path, toml: &str) -> Output {
    let s = dir.join("s.toml");
    std::fs::write(&s, toml).unwrap();
    let paths = dir.join("p.json");
    std::fs::write(
        &paths,
        r#"{"paths": [[[10, 10], [20, 15], [25, 20], [30, 25]]]}"#,
    )
    .unwrap();
    Command::new(env!("CARGO_BIN_EXE_asdplan"))
        .arg("eval")
        .arg(&s)
        .arg(&paths)
        .args(["--backend", "cpu"])
        .output()
        .unwrap()
}

fn assert_bad(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("s.toml"),
        "the scenario file is not named: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

/// projected.toml with its grid file made absolute, then `edit` applied.
fn projected(edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(data("projected.toml")).unwrap();
    let abs = data("projected.nc").display().to_string();
    edit(text.replace("\"projected.nc\"", &format!("{abs:?}")))
}

fn with_file(file: &Path) -> String {
    projected(|t| {
        t.replace(
            &format!("{:?}", data("projected.nc").display().to_string()),
            &format!("{:?}", file.display().to_string()),
        )
    })
}

#[test]
fn a_projected_grid_with_its_own_origin_is_placed_by_origin_xy() {
    // projected-offset.nc is projected.nc with its X/Y shifted by (-2,952.8, 1,250) km, and
    // its scenario says so in domain.origin_xy (MODEL.md §17): the same currents, land and
    // times, so the same paths cost the same (to rounding in the shifted axes).
    let (a, cps, n) = load("projected");
    let (b, cps_b, _) = load("projected-offset");
    assert_eq!(cps, cps_b);
    let ea = evaluate(&mut CpuEvaluator::new(&a), &cps, n);
    let eb = evaluate(&mut CpuEvaluator::new(&b), &cps, n);
    for (i, (x, y)) in ea.iter().zip(&eb).enumerate() {
        assert_eq!(x.failure, y.failure, "path {i}");
        match (x.travel_time_s, y.travel_time_s) {
            (Some(p), Some(q)) => assert!((p - q).abs() <= 1e-12 * p, "path {i}: {p} vs {q}"),
            (p, q) => assert_eq!(p, q, "path {i}"),
        }
    }
}

#[test]
fn a_forecast_in_two_files_is_the_one_file() {
    // projected-a.nc and projected-b.nc hold projected.nc's first and last two frames: read
    // as one time series (MODEL.md §17) they are the same grid, so every path costs the same
    // to the bit.
    let one = Scenario::load(&data("projected.toml")).unwrap();
    let two = Scenario::load(&data("projected-split.toml")).unwrap();
    let (g1, g2) = (
        one.current.grid.as_ref().unwrap(),
        two.current.grid.as_ref().unwrap(),
    );
    assert_eq!(g2.times_s, g1.times_s);
    assert_eq!((&g2.u, &g2.v, &g2.land), (&g1.u, &g1.v, &g1.land));
    let (_, cps, n) = load("projected");
    assert_eq!(
        evaluate(&mut CpuEvaluator::new(&two), &cps, n),
        evaluate(&mut CpuEvaluator::new(&one), &cps, n)
    );
    // Results name both files and hash them together.
    let id = asdplan::model::scenario::ScenarioId::of(&two);
    let files = id.grid_file.unwrap();
    assert!(
        files.contains("projected-a.nc, ") && files.ends_with("projected-b.nc"),
        "{files}"
    );
    assert_ne!(
        id.grid_sha256,
        asdplan::model::scenario::ScenarioId::of(&one).grid_sha256
    );
}

#[test]
fn a_time_axis_in_plain_seconds_counts_from_its_own_epoch() {
    // projected-seconds.nc is projected.nc with its time axis in plain `second` (as CROCO
    // writes), and its scenario starts 600 s into that axis as projected's starts at 06:10
    // on an axis from 06:00 (MODEL.md §17): the same frames relative to the start, so the
    // same costs to the bit; with no date the mission has no absolute start.
    let one = Scenario::load(&data("projected.toml")).unwrap();
    let plain = Scenario::load(&data("projected-seconds.toml")).unwrap();
    let (g1, g2) = (
        one.current.grid.as_ref().unwrap(),
        plain.current.grid.as_ref().unwrap(),
    );
    assert_eq!(g2.times_s, g1.times_s);
    assert!(!g2.origin.dated && g1.origin.dated);
    assert_eq!(plain.start_epoch, None);
    assert_eq!(
        asdplan::model::scenario::ScenarioId::of(&plain).start_time,
        None
    );
    let (_, cps, n) = load("projected");
    assert_eq!(
        evaluate(&mut CpuEvaluator::new(&plain), &cps, n),
        evaluate(&mut CpuEvaluator::new(&one), &cps, n)
    );
}

#[test]
fn every_grid_rule_is_an_exit_2_error_naming_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The unedited scenario is fine, so each failure below is the edit's.
    let ok = eval_scenario(d, &projected(|t| t));
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );

    let bad = |name: &str| data(&format!("bad/{name}"));
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            with_file(&d.join("missing.nc")),
            vec!["current.grid.file", "missing.nc"],
        ),
        (
            with_file(&data("projected.toml")),
            vec!["current.grid.file", "not a readable NetCDF"],
        ),
        (
            with_file(&bad("units.nc")),
            vec!["current.grid.u", "knots", "m/s"],
        ),
        (
            with_file(&bad("nonmonotonic.nc")),
            vec!["variable `x`", "monotonic"],
        ),
        (
            with_file(&bad("time_units.nc")),
            vec!["variable `time`", "fortnights"],
        ),
        (
            with_file(&bad("calendar.nc")),
            vec!["variable `time`", "noleap"],
        ),
        (
            with_file(&bad("no_velocity.nc")),
            vec!["current.grid.u", "standard_name"],
        ),
        (
            with_file(&bad("dims.nc")),
            vec!["current.grid.v", "dimensions"],
        ),
        (
            projected(|t| t.replace("width = 40.0", "width = 400.0")),
            vec!["variable `x`", "does not cover"],
        ),
        (
            projected(|t| t.replace("2026-12-13T06:10:00Z", "2026-12-14T06:10:00Z")),
            vec!["mission.start_time", "after the grid's last frame"],
        ),
        (
            projected(|t| t.replace("2026-12-13T06:10:00Z", "tomorrow")),
            vec!["mission.start_time", "tomorrow"],
        ),
        (
            projected(|t| t.replace("[current.grid]", "[current.grid]\ndepth = 3")),
            vec!["depth", "unknown field"],
        ),
        (
            projected(|t| {
                t.replace("\"projected.nc\"", "\"x.nc\"")
                    .replace("[current.grid]", "[current.gridx]")
            }),
            vec!["current"],
        ),
        (
            projected(|t| {
                let cut = t.find("[current.grid]").unwrap();
                t[..cut].to_string()
            }),
            vec!["mission.start_time", "no grid"],
        ),
    ];
    for (toml, needles) in &cases {
        assert_bad(&eval_scenario(d, toml), needles);
    }

    // A geographic grid without an origin, and a depth index out of range.
    let cmems = std::fs::read_to_string(data("cmems.toml"))
        .unwrap()
        .replace(
            "\"cmems.nc\"",
            &format!("{:?}", data("cmems.nc").display().to_string()),
        );
    let no_origin = cmems
        .replace("origin_lonlat = [10.0, 43.0]\n", "")
        .replace("start_lonlat = [10.05, 43.05]", "start = [4.0, 5.0]");
    assert_bad(&eval_scenario(d, &no_origin), &["domain.origin_lonlat"]);
    // domain.origin_xy places a projected grid only: not a lon/lat one, not a missing one.
    let xy = "[domain]\norigin_xy = [1000.0, 2000.0]";
    assert_bad(
        &eval_scenario(d, &cmems.replacen("[domain]", xy, 1)),
        &["domain.origin_xy", "projected"],
    );
    let no_grid = std::fs::read_to_string(testkit::root().join("scenarios/paper-fixed.toml"))
        .unwrap()
        .replacen("[domain]", xy, 1);
    assert_bad(
        &eval_scenario(d, &no_grid),
        &["domain.origin_xy", "no grid"],
    );
    // Several files: in time order, on one grid, none empty.
    let split = |files: &[&str]| {
        let list: Vec<String> = files
            .iter()
            .map(|f| format!("{:?}", data(f).display().to_string()))
            .collect();
        projected(|t| {
            let abs = format!("{:?}", data("projected.nc").display().to_string());
            t.replace(&abs, &format!("[{}]", list.join(", ")))
        })
    };
    assert_bad(
        &eval_scenario(d, &split(&["projected-b.nc", "projected-a.nc"])),
        &["current.grid.file[1]", "is not after", "time order"],
    );
    assert_bad(
        &eval_scenario(d, &split(&["projected-a.nc", "projected-offset.nc"])),
        &["current.grid.file[1]", "is not on the grid of"],
    );
    assert_bad(
        &eval_scenario(d, &split(&[])),
        &["current.grid.file", "at least one"],
    );
    assert!(
        eval_scenario(d, &split(&["projected-a.nc", "projected-b.nc"]))
            .status
            .success()
    );
    // A start time in the axis's own terms: a number for plain seconds, a date otherwise.
    let seconds = std::fs::read_to_string(data("projected-seconds.toml"))
        .unwrap()
        .replace(
            "\"projected-seconds.nc\"",
            &format!("{:?}", data("projected-seconds.nc").display().to_string()),
        );
    let dated_start = "start_time = \"2026-12-13T06:10:00Z\"";
    let plain_start = "start_time = 600.0";
    assert_bad(
        &eval_scenario(d, &seconds.replace(plain_start, dated_start)),
        &["mission.start_time", "plain seconds"],
    );
    assert_bad(
        &eval_scenario(d, &seconds.replace(plain_start, "start_time = 99999.0")),
        &[
            "mission.start_time",
            "after the grid's last frame",
            "7200 s",
        ],
    );
    assert_bad(
        &eval_scenario(d, &projected(|t| t.replace(dated_start, plain_start))),
        &["mission.start_time", "is dated"],
    );
    // A projected grid whose axes do not start at 0 says how to place the domain on it.
    let offset = std::fs::read_to_string(data("projected-offset.toml"))
        .unwrap()
        .replace(
            "\"projected-offset.nc\"",
            &format!("{:?}", data("projected-offset.nc").display().to_string()),
        );
    assert_bad(
        &eval_scenario(
            d,
            &offset.replace("origin_xy = [-2952800.0, 1250000.0]\n", ""),
        ),
        &["does not cover", "domain.origin_xy"],
    );
    assert_bad(
        &eval_scenario(d, &cmems.replace("depth_index = 1", "depth_index = 2")),
        &["current.grid.depth_index", "2 depth levels"],
    );
    assert_bad(
        &eval_scenario(
            d,
            &cmems.replace(
                "start_lonlat = [10.05, 43.05]",
                "start_lonlat = [10.05, 43.05]\nstart = [1.0, 1.0]",
            ),
        ),
        &["mission.start", "exactly one"],
    );
}

#[test]
fn truncated_and_hostile_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for name in ["projected.nc", "cmems.nc", "hycom.nc"] {
        let bytes = std::fs::read(data(name)).unwrap();
        for cut in [8, 64, 300, bytes.len() / 2, bytes.len() - 16] {
            let f = d.join(format!("cut-{cut}-{name}"));
            std::fs::write(&f, &bytes[..cut]).unwrap();
            let o = eval_scenario(d, &with_file(&f));
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} cut at {cut}: {err}");
            assert!(!err.contains("panicked") && err.contains("s.toml"), "{err}");
        }
        // Bytes flipped in the header.
        let mut flipped = bytes.clone();
        for i in (8..flipped.len().min(600)).step_by(37) {
            flipped[i] ^= 0x5a;
        }
        let f = d.join(format!("flipped-{name}"));
        std::fs::write(&f, &flipped).unwrap();
        let o = eval_scenario(d, &with_file(&f));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(0) | Some(2)),
            "{name} flipped: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn grid_info_describes_a_file() {
    let f = data("hycom.nc");
    let o = asdplan(&["grid-info", f.to_str().unwrap(), "--json"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["u"], "water_u");
    assert_eq!(v["geographic"], true);
    assert_eq!(v["frames"], 3);
    assert_eq!(v["time_range"][0], "2026-12-13T00:00:00Z");
    assert_eq!(v["x_range"][0].as_f64().unwrap(), 284.98);
    let land = v["land_fraction"].as_f64().unwrap();
    assert!(land > 0.05 && land < 0.5, "{land}");
    let o = asdplan(&["grid-info", data("hycom.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a readable NetCDF"));
    // No scenario is involved, so no scenario key is blamed.
    let o = asdplan(&["grid-info", "/nonexistent/nope.nc"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("nope.nc") && !err.contains("current.grid"),
        "{err}"
    );
}

#[test]
fn plan_and_the_baseline_avoid_land_in_a_time_varying_current() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let sc = root.join("scenarios/double-gyre.toml");
    let s = Scenario::load(&sc).unwrap();
    assert!(!s.current.is_steady() && s.current.grid.as_ref().unwrap().land.iter().any(|&l| l));
    // The straight line crosses the island.
    let straight = testkit::straight_control_points(&s);
    let e = evaluate(&mut CpuEvaluator::new(&s), &straight, 1)[0];
    assert_eq!(e.failure, Some(asdplan::evaluation::Failure::Land));

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan");
    let o = asdplan(&[
        "plan",
        sc.to_str().unwrap(),
        "--backend",
        "cpu",
        "--budget",
        "6000",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(r["feasible"], true);
    let gap = r["gap"]["total_pct"].as_f64().unwrap();
    assert!(gap.abs() < 1.0, "gap {gap} %");
    let id = &r["settings"]["scenario"];
    assert_eq!(id["grid_sha256"].as_str().unwrap().len(), 64);
    assert!(
        id["grid_file"]
            .as_str()
            .unwrap()
            .ends_with("double-gyre.nc")
    );

    let g = dir.path().join("graph");
    let o = asdplan(&[
        "plan",
        sc.to_str().unwrap(),
        "--algo",
        "graph",
        "--quiet",
        "--out",
        g.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(g.join("result.json")).unwrap()).unwrap();
    assert_eq!(r["feasible"], true, "{r}");
}

/// In a current that grows in time along the route, the lattice (timed at each label's
/// departure) and the evaluator agree with the ODE solution `l = V T + k T^2 / 2`.
#[test]
fn the_baseline_follows_a_time_varying_current() {
    use asdplan::model::field::grid::{Grid, GridOrigin};
    use asdplan::planning::graph::{GraphSettings, baseline};
    let mut s = testkit::open_scenario(4);
    let d = [59.0 / 59f64.hypot(79.0), 79.0 / 59f64.hypot(79.0)];
    let k = 1e-4;
    let (nx, ny) = (11, 11);
    let xs: Vec<f64> = (0..nx).map(|i| i as f64 * 10.0).collect();
    let times = vec![0.0, 40_000.0];
    let (mut u, mut v) = (Vec::new(), Vec::new());
    for &t in &times {
        for _ in 0..nx * ny {
            u.push(k * t * d[0]);
            v.push(k * t * d[1]);
        }
    }
    s.current.grid = Some(std::sync::Arc::new(Grid {
        origin: GridOrigin {
            files: vec!["in-code".into()],
            sha256: String::new(),
            u_variable: "u".into(),
            v_variable: "v".into(),
            geographic: false,
            start_epoch: 0.0,
            dated: true,
            mapping: None,
            origin_xy: [0.0, 0.0],
            rotated: false,
        },
        xs: xs.clone(),
        ys: xs,
        times_s: times,
        u,
        v,
        land: vec![false; (nx - 1) * (ny - 1)],
        land_nodes: vec![false; nx * ny],
        clamp_to: [100.0, 100.0],
        curvilinear: None,
        frames_read: asdplan::model::field::grid::FramesRead::all(2),
    }));
    let b = baseline(&s, &GraphSettings::default()).unwrap();
    let l = s.straight_distance_m();
    let want = (-5.0 + (25.0 + 2.0 * k * l).sqrt()) / k;
    let got = b.refined.trace.evaluation.cost_s;
    assert!((got - want).abs() < 2e-3 * want, "{got} vs {want}");
}

/// A changed forecast is a different study: `--resume` refuses runs made on the old file.
#[test]
fn resume_refuses_a_changed_netcdf_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(data("projected.toml"), d.join("s.toml")).unwrap();
    std::fs::copy(data("projected.nc"), d.join("projected.nc")).unwrap();
    let s = d.join("s.toml");
    let out = d.join("study");
    let study = |extra: &[&str]| {
        let mut args = vec![
            "montecarlo",
            s.to_str().unwrap(),
            "--runs",
            "1",
            "--algos",
            "qpso",
            "--schemes",
            "asd",
            "--pop",
            "8",
            "--iters",
            "3",
            "--no-baseline",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        asdplan(&args)
    };
    assert_eq!(study(&[]).status.code(), Some(0));
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("study.json")).unwrap()).unwrap();
    assert_eq!(spec["grid_sha256"].as_str().unwrap().len(), 64);
    assert_eq!(study(&["--resume"]).status.code(), Some(0));
    // The same TOML over another forecast: the CMEMS-like file's bytes under the old name
    // would not cover the domain, so flip one velocity byte at the end of the file instead.
    let nc = d.join("projected.nc");
    let mut bytes = std::fs::read(&nc).unwrap();
    let n = bytes.len();
    bytes[n - 3] ^= 0x01;
    std::fs::write(&nc, &bytes).unwrap();
    let o = study(&["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("gridded current file"), "{err}");
}

#[test]
fn grid_info_prints_a_scenario_skeleton_that_loads_for_every_layout() {
    for name in FIXTURES.iter().chain(&CURVILINEAR) {
        let file = data(&format!("{name}.nc"));
        let o = asdplan(&["grid-info", file.to_str().unwrap(), "--scenario"]);
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(
            o.status.code(),
            Some(0),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // It loads beside the file, as a scenario saved there would.
        let s = Scenario::from_toml(&text, &data("skeleton.toml"))
            .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        assert!(s.current.grid.is_some() && s.domain.width >= 2.0, "{name}");
        assert!(text.contains(&format!("file = \"{name}.nc\"")), "{text}");
    }
}

/// A forecast two days long for a mission of hours (MODEL.md §17: read the frames from the
/// start to a bound on the arrival). tidal.nc has hourly frames from 00:00; the mission starts
/// at 06:30, so frame 6 (06:00) is the first any path uses. With m = 2 the planner's paths are
/// at most 7 domain diagonals long (`arrival_bound_m`: 109.3 km) and, the fastest node of
/// frames 6..=28 being 0.5205 m/s (by hand from the file's formula), arrive within
/// 109.3 km / (2 - 0.5205) m/s = 20.53 h, which frame 28 (21.5 h after the start) is the
/// first to pass: frames 6..=28 are read. A plan on them is the plan on every frame, to the
/// bit, and no path it timed ran past them.
#[test]
fn a_long_forecast_is_read_from_the_start_to_the_bound_on_the_arrival() {
    use asdplan::model::scenario::Frames;
    let path = data("tidal.toml");
    let all = Scenario::load(&path).unwrap();
    let cut = Scenario::load_with(&path, Frames::ToArrivalBound).unwrap();
    let (ga, gc) = (
        all.current.grid.as_ref().unwrap(),
        cut.current.grid.as_ref().unwrap(),
    );
    assert_eq!(
        (ga.frames_read.first, ga.frames(), ga.frames_read.cut_after),
        (6, 42, false)
    );
    assert_eq!(
        (gc.frames_read.first, gc.frames(), gc.frames_read.in_files),
        (6, 23, 48)
    );
    assert!(gc.frames_read.cut_after);
    assert_eq!(gc.times_s[0], -1800.0);
    assert_eq!(gc.times_s[22], 21.5 * 3600.0);
    assert_eq!(gc.times_s[..], ga.times_s[..23]);
    assert_eq!(gc.u[..], ga.u[..23 * 13 * 11]);

    let options = asdplan::PlanOptions {
        search: asdplan::planning::SearchOptions {
            budget: Some(3000),
            ..Default::default()
        },
        backend: asdplan::evaluation::backend::Backend::Cpu,
        ..Default::default()
    };
    let a = asdplan::plan(&all, &options).unwrap();
    let c = asdplan::plan(&cut, &options).unwrap();
    assert!(a.feasible);
    assert_eq!(
        a.best_cost_s.map(f64::to_bits),
        c.best_cost_s.map(f64::to_bits)
    );
    assert_eq!(a.control_points_cells, c.control_points_cells);
    assert!(!cut.passed_frames_read());

    // A time after the last frame read is recorded (where a later frame would have been used).
    let field = asdplan::model::field::grid::Grid::sample;
    assert!(field(gc, 20.0 * 3600.0, [5.0, 5.0]).is_some() && !cut.passed_frames_read());
    assert_eq!(
        field(gc, 30.0 * 3600.0, [5.0, 5.0]),
        field(gc, 21.5 * 3600.0, [5.0, 5.0])
    );
    assert!(cut.passed_frames_read());
    // On every frame there is nothing to pass.
    let _ = field(ga, 60.0 * 3600.0, [5.0, 5.0]);
    assert!(!all.passed_frames_read());
}

/// A curvilinear forecast in two files (MODEL.md §17) is the one file: curvilinear-a.nc and
/// curvilinear-b.nc hold curvilinear.nc's first two frames and its last, on the same nodes,
/// so every path costs the same to the bit; out of order, or on other nodes, they are exit-2
/// errors naming the file at fault.
#[test]
fn a_curvilinear_forecast_in_two_files_is_the_one_file() {
    let one = Scenario::load(&data("curvilinear.toml")).unwrap();
    let two = Scenario::load(&data("curvilinear-split.toml")).unwrap();
    let (g1, g2) = (
        one.current.grid.as_ref().unwrap(),
        two.current.grid.as_ref().unwrap(),
    );
    assert_eq!(g2.times_s, g1.times_s);
    assert_eq!((&g2.u, &g2.v, &g2.land), (&g1.u, &g1.v, &g1.land));
    let (_, cps, n) = load("curvilinear");
    assert_eq!(
        evaluate(&mut CpuEvaluator::new(&two), &cps, n),
        evaluate(&mut CpuEvaluator::new(&one), &cps, n)
    );

    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(data("curvilinear-split.toml")).unwrap();
    let with = |files: &[&str]| {
        let list: Vec<String> = files
            .iter()
            .map(|f| format!("{:?}", data(f).display().to_string()))
            .collect();
        text.replace(
            "[\"curvilinear-a.nc\", \"curvilinear-b.nc\"]",
            &format!("[{}]", list.join(", ")),
        )
    };
    assert_bad(
        &eval_scenario(d.path(), &with(&["curvilinear-b.nc", "curvilinear-a.nc"])),
        &["current.grid.file[1]", "is not after", "time order"],
    );
    assert_bad(
        &eval_scenario(d.path(), &with(&["curvilinear-a.nc", "croco.nc"])),
        &["current.grid.file[1]", "is not on the grid of"],
    );
    assert!(
        eval_scenario(d.path(), &with(&["curvilinear-a.nc", "curvilinear-b.nc"]))
            .status
            .success()
    );
}

#[test]
fn a_run_before_the_forecasts_first_frame_or_past_its_last_is_told() {
    // projected.toml: four frames, 06:00 to 08:00 UTC; the mission starts at 06:10.
    let s = Scenario::load(&data("projected.toml")).unwrap();
    let g = s.current.grid.as_ref().unwrap();
    assert_eq!(g.coverage(3600.0), None, "07:10 is covered");
    let c = g.coverage(7800.0).unwrap();
    assert_eq!((c.held_before_s, c.held_after_s), (0.0, 1200.0));
    assert_eq!(
        (c.first_frame.as_str(), c.last_frame.as_str()),
        ("2026-12-13T06:00:00Z", "2026-12-13T08:00:00Z")
    );
    let w = c.warnings("the plan");
    assert!(
        w.len() == 1 && w[0].contains("0:20:00 (1200 s) past") && w[0].contains("08:00:00Z"),
        "{w:?}"
    );
    // Three hours before the first frame: held until it, both ways when it also ends late.
    let dir = tempfile::tempdir().unwrap();
    let early = dir.path().join("s.toml");
    std::fs::write(
        &early,
        projected(|t| t.replace("2026-12-13T06:10:00Z", "2026-12-13T03:00:00Z")),
    )
    .unwrap();
    let e = Scenario::load(&early).unwrap();
    let c = e.current.grid.as_ref().unwrap().coverage(7200.0).unwrap();
    assert_eq!((c.held_before_s, c.held_after_s), (10800.0, 0.0));
    let c = e.current.grid.as_ref().unwrap().coverage(20000.0).unwrap();
    assert_eq!(
        (c.held_before_s, c.held_after_s),
        (10800.0, 20000.0 - 18000.0)
    );
    // The plan says it on stderr and in result.json (it takes about 10 h, the frames 2).
    let out = dir.path().join("plan");
    let o = asdplan(&[
        "plan",
        early.to_str().unwrap(),
        "--backend",
        "cpu",
        "--budget",
        "3000",
        "--no-baseline",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("before the forecast's first frame (2026-12-13T06:00:00Z)")
            && err.contains("past the forecast's last frame (2026-12-13T08:00:00Z)"),
        "{err}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let t = r["travel_time_s"].as_f64().unwrap();
    let fc = &r["forecast_coverage"];
    assert_eq!(fc["held_before_s"].as_f64(), Some(10800.0));
    assert!(
        (fc["held_after_s"].as_f64().unwrap() - (t - 18000.0)).abs() < 1e-6,
        "{fc}"
    );
}

#[test]
fn croco_output_as_croco_writes_it_reads_as_the_roms_named_c_grid() {
    // croco-native.nc: croco.nc's values with CROCO's own naming, u on (eta_rho, xi_u) and v
    // on (eta_v, xi_rho), beside 1-D grid-index variables xi_rho, eta_rho, xi_u, eta_v
    // (axis X/Y, no units) that once made the reader take the file for a rectilinear one.
    let roms = Scenario::load(&data("croco.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let native = dir.path().join("s.toml");
    let text = std::fs::read_to_string(data("croco.toml"))
        .unwrap()
        .replace(
            "\"croco.nc\"",
            &format!("{:?}", data("croco-native.nc").display().to_string()),
        );
    std::fs::write(&native, text).unwrap();
    let croco = Scenario::load(&native).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (
        roms.current.grid.as_ref().unwrap(),
        croco.current.grid.as_ref().unwrap(),
    );
    assert!(b.curvilinear.is_some() && b.origin.rotated);
    assert_eq!(
        (&a.u, &a.v, &a.land, &a.land_nodes, &a.times_s),
        (&b.u, &b.v, &b.land, &b.land_nodes, &b.times_s)
    );
    assert_eq!(a.curvilinear, b.curvilinear);
}

#[test]
fn every_cf_spelling_of_degrees_reads_on_a_rectilinear_axis() {
    let dir = tempfile::tempdir().unwrap();
    let base = Scenario::load(&data("hycom.toml")).unwrap();
    for (lon, lat) in [
        ("degree_east", "degree_north"),
        ("degree_E", "degrees_N"),
        ("degreesE", "degreeN"),
    ] {
        let file = dir.path().join(format!("{lon}.nc"));
        edited_fixture(
            "hycom",
            &file,
            &format!("d['lon'].units = {lon:?}\nd['lat'].units = {lat:?}\n"),
        );
        let s = dir.path().join("s.toml");
        let text = std::fs::read_to_string(data("hycom.toml"))
            .unwrap()
            .replace("\"hycom.nc\"", &format!("{:?}", file.display().to_string()));
        std::fs::write(&s, text).unwrap();
        let got = Scenario::load(&s).unwrap_or_else(|e| panic!("{lon}/{lat}: {e}"));
        let (g, b) = (
            got.current.grid.as_ref().unwrap(),
            base.current.grid.as_ref().unwrap(),
        );
        assert_eq!((&g.xs, &g.ys, &g.u), (&b.xs, &b.ys, &b.u), "{lon}/{lat}");
    }
    // Not a longitude: refused, naming the axis and what was expected.
    let file = dir.path().join("bad.nc");
    edited_fixture("hycom", &file, "d['lon'].units = 'furlongs'\n");
    let o = asdplan(&["grid-info", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.code() == Some(2) && err.contains("`lon`") && err.contains("furlongs"),
        "{err}"
    );
}

#[test]
fn velocities_without_units_are_an_exit_2_error_naming_the_file_and_variable() {
    // Some ROMS test files write none; a speed is never guessed.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("no-units.nc");
    edited_fixture("hycom", &file, "d['water_u'].delncattr('units')\n");
    let text = std::fs::read_to_string(data("hycom.toml"))
        .unwrap()
        .replace("\"hycom.nc\"", &format!("{:?}", file.display().to_string()));
    let o = eval_scenario(dir.path(), &text);
    assert_bad(
        &o,
        &[
            "current.grid.u",
            "`water_u` has no `units` attribute",
            "m s-1",
        ],
    );
}

#[test]
fn a_start_or_goal_on_land_is_an_exit_2_error_with_the_nearest_point_at_sea() {
    let s = Scenario::load(&data("cmems.toml")).unwrap();
    let field = s.current.field();
    let d = &s.domain;
    let land = (0..400)
        .map(|k| {
            [
                (k % 20) as f64 * d.width / 20.0 + 0.3,
                (k / 20) as f64 * d.height / 20.0 + 0.3,
            ]
        })
        .find(|&p| !asdplan::model::water::at_sea(field.as_ref(), p))
        .expect("the cmems fixture has land");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(data("cmems.toml"))
        .unwrap()
        .replace(
            "\"cmems.nc\"",
            &format!("{:?}", data("cmems.nc").display().to_string()),
        );
    let mut t: toml::Table = text.parse().unwrap();
    let mission = t["mission"].as_table_mut().unwrap();
    mission.remove("goal_lonlat");
    mission.insert(
        "goal".into(),
        toml::Value::Array(vec![land[0].into(), land[1].into()]),
    );
    let o = eval_scenario(dir.path(), &toml::to_string(&t).unwrap());
    assert_bad(
        &o,
        &[
            "mission.goal",
            "a point at sea",
            "lat ",
            "the nearest point at sea is",
        ],
    );
    // The nearest point at sea is at sea, and near.
    let near = asdplan::model::water::nearest_sea(field.as_ref(), d, land).unwrap();
    assert!(asdplan::model::water::at_sea(field.as_ref(), near));
    assert!((near[0] - land[0]).hypot(near[1] - land[1]) < d.width.max(d.height) / 2.0);
}

#[test]
fn a_start_time_without_its_zone_is_refused_not_guessed() {
    let dir = tempfile::tempdir().unwrap();
    for bare in ["2026-12-13 06:10", "2026-12-13T06:10:00", "2026-12-13"] {
        let o = eval_scenario(
            dir.path(),
            &projected(|t| t.replace("2026-12-13T06:10:00Z", bare)),
        );
        assert_bad(&o, &["mission.start_time", "with its zone", bare]);
    }
    // An offset names the zone: 07:10 at +01:00 is the fixture's 06:10 UTC.
    let s = dir.path().join("o.toml");
    std::fs::write(
        &s,
        projected(|t| t.replace("2026-12-13T06:10:00Z", "2026-12-13T07:10:00+01:00")),
    )
    .unwrap();
    let a = Scenario::load(&s).unwrap();
    let b = Scenario::load(&data("projected.toml")).unwrap();
    assert_eq!(a.start_epoch, b.start_epoch);
}

#[test]
fn a_c_grids_lon_rho_with_wrong_units_still_reads_by_its_name() {
    // Seen in the wild: lon_rho whose `units` say metres, lat_rho's east. The 2-D
    // coordinates are placed by their names and standard names (MODEL.md §17), so the grid
    // reads exactly as the fixture does.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("wrong-units.nc");
    edited_fixture(
        "croco",
        &file,
        "d['lon_rho'].units = 'meter'\nd['lat_rho'].units = 'degrees_east'\n",
    );
    let s = dir.path().join("s.toml");
    let text = std::fs::read_to_string(data("croco.toml"))
        .unwrap()
        .replace("\"croco.nc\"", &format!("{:?}", file.display().to_string()));
    std::fs::write(&s, text).unwrap();
    let got = Scenario::load(&s).unwrap_or_else(|e| panic!("{e}"));
    let want = Scenario::load(&data("croco.toml")).unwrap();
    let (g, w) = (
        got.current.grid.as_ref().unwrap(),
        want.current.grid.as_ref().unwrap(),
    );
    assert_eq!((&g.u, &g.v, &g.curvilinear), (&w.u, &w.v, &w.curvilinear));
}

/// A copy of the fixture `name`.nc at `file`, edited by netCDF4-python: `edit` is statements
/// on `d`, the open dataset (`\n` between them).
fn edited_fixture(name: &str, file: &Path, edit: &str) {
    std::fs::copy(data(&format!("{name}.nc")), file).unwrap();
    let script = format!(
        "from netCDF4 import Dataset\nd = Dataset({:?}, 'a')\n{edit}d.close()\n",
        file.display().to_string()
    );
    let o = Command::new("python3")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The lookups that locate a point once for several times (the predictor step's two looks,
/// `CurrentField::velocity_then`; the level set's frames, `velocities_at_times`) give the
/// bits of a lookup per time, on every rectilinear and curvilinear fixture, over land and
/// off the grid too.
#[test]
fn a_point_located_once_samples_as_a_lookup_per_time() {
    let same = |a: [f64; 2], b: [f64; 2]| {
        a[0].to_bits() == b[0].to_bits() && a[1].to_bits() == b[1].to_bits()
    };
    for name in FIXTURES.iter().chain(&CURVILINEAR) {
        let (s, _, _) = load(name);
        let field = s.current.field();
        let span = s
            .current
            .grid
            .as_ref()
            .map_or(0.0, |g| g.times_s[g.times_s.len() - 1]);
        let (mut xs, mut ys, mut ts) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..400 {
            let f = k as f64 * 0.618_034 % 1.0;
            let g = k as f64 * 0.414_214 % 1.0;
            xs.push(-2.0 + f * (s.domain.width + 4.0));
            ys.push(-2.0 + g * (s.domain.height + 4.0));
            ts.push(-3600.0 + (k % 17) as f64 / 16.0 * (span + 7200.0));
        }
        for k in 0..xs.len() {
            let p = [xs[k], ys[k]];
            let (t, t2) = (ts[k], ts[(k + 5) % ts.len()]);
            let (first, second) = field.velocity_then(t, p, &mut |_| Some(t2));
            assert!(same(first, field.velocity(t, p)), "{name} at {p:?}, {t}");
            assert!(
                same(second.unwrap(), field.velocity(t2, p)),
                "{name} at {p:?}, {t2}"
            );
            assert!(field.velocity_then(t, p, &mut |_| None).1.is_none());
        }
        let times = [ts[0], ts[3], ts[9]];
        let n = xs.len();
        let (mut u, mut v) = (vec![0.0; 3 * n], vec![0.0; 3 * n]);
        field.velocities_at_times(&times, &xs, &ys, &mut u, &mut v);
        for (k, &t) in times.iter().enumerate() {
            let (mut uk, mut vk) = (vec![0.0; n], vec![0.0; n]);
            field.velocities(t, &xs, &ys, &mut uk, &mut vk);
            for i in 0..n {
                assert!(
                    same([u[k * n + i], v[k * n + i]], [uk[i], vk[i]]),
                    "{name} frame {k} point {i}"
                );
            }
        }
    }
}
