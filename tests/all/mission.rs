//! `asdplan mission` (MODEL.md §16): plan once collides with a ship the forecast believed at
//! rest, re-planning arrives; the executed time is the §4 time of the flown track; bad pairs
//! and flags are exit-2 errors.

use crate::asdplan;
use std::path::PathBuf;
use std::process::Output;

use asdplan::Scenario;

fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"))
}

/// A quick mission on the bundled ship pair: small budgets, no baseline.
fn mission(out: &std::path::Path, extra: &[&str]) -> (Output, serde_json::Value) {
    let (f, t) = (scenario("ship-forecast"), scenario("ship-truth"));
    let mut args = vec![
        "mission",
        f.to_str().unwrap(),
        "--truth",
        t.to_str().unwrap(),
        "--backend",
        "cpu",
        "--no-baseline",
        "--budget",
        "3000",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = asdplan(&args);
    let v = std::fs::read_to_string(out.join("mission.json"))
        .map(|t| serde_json::from_str(&t).unwrap())
        .unwrap_or(serde_json::Value::Null);
    (o, v)
}

/// The §4 time of a track in the truth, written out here independently of the code: each
/// segment in the truth's current at its midpoint (MODEL.md §2 by its literal formula,
/// `velocity_direct`), the water speed spent so the ground velocity points along it. The
/// bundled truth has no current, so this is the track's length over V; the test also pins
/// that.
fn section4_time(truth: &Scenario, track: &[serde_json::Value]) -> f64 {
    let cell = truth.domain.cell_size_m;
    let v = truth.speed_mps;
    let p = |x: &serde_json::Value| [x[0].as_f64().unwrap(), x[1].as_f64().unwrap()];
    let mut t = 0.0;
    for w in track.windows(2) {
        let (a, b) = (p(&w[0]), p(&w[1]));
        let c = truth
            .current
            .velocity_direct([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
        let (dx, dy) = ((b[0] - a[0]) * cell, (b[1] - a[1]) * cell);
        let l = dx.hypot(dy);
        if l == 0.0 {
            continue;
        }
        let (ux, uy) = (dx / l, dy / l);
        let along = c[0] * ux + c[1] * uy;
        let across = c[0] * uy - c[1] * ux;
        t += l / (along + (v * v - across * across).sqrt());
    }
    t
}

/// The track's length, metres.
fn track_length_m(truth: &Scenario, track: &[serde_json::Value]) -> f64 {
    let p = |x: &serde_json::Value| [x[0].as_f64().unwrap(), x[1].as_f64().unwrap()];
    let cell = truth.domain.cell_size_m;
    track
        .windows(2)
        .map(|w| {
            let (a, b) = (p(&w[0]), p(&w[1]));
            (b[0] - a[0]).hypot(b[1] - a[1]) * cell
        })
        .sum()
}

#[test]
fn replanning_avoids_the_ship_that_plan_once_meets() {
    let dir = tempfile::tempdir().unwrap();
    // 10 m of clearance: at this small budget the optimizer grazes the ship's disc, where
    // rounding decides (`--clearance 0`, MODEL.md §16's default, is the run in
    // docs/MISSIONS.md).
    let (o, m) = mission(
        dir.path(),
        &["--replan-every", "1800", "--also-cold", "--clearance", "10"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("plan once: failed (collision)"), "{out}");

    assert_eq!(m["once"]["succeeded"], false);
    assert_eq!(m["once"]["failure"], "collision");
    assert_eq!(m["succeeded"], true, "{}", m["failure"]);
    let executed = m["executed_time_s"].as_f64().unwrap();
    let open = m["open_water_time_s"].as_f64().unwrap();
    assert!((open - 113_137.08 / 5.0).abs() < 1.0, "{open}");
    assert!(
        executed > open && executed < 1.05 * open,
        "{executed} vs {open}"
    );

    // The track runs S to D with the truth times, and its §4 time is the executed time.
    let truth = Scenario::load(&scenario("ship-truth")).unwrap();
    let track = m["track"].as_array().unwrap();
    let first = &track[0];
    let last = track.last().unwrap();
    assert_eq!(
        (first[0].as_f64(), first[1].as_f64(), first[2].as_f64()),
        (Some(10.0), Some(10.0), Some(0.0))
    );
    assert_eq!(
        (last[0].as_f64(), last[1].as_f64()),
        (Some(90.0), Some(90.0))
    );
    assert_eq!(last[2].as_f64().unwrap(), executed);
    let t4 = section4_time(&truth, track);
    assert!(
        (t4 - executed).abs() < 1e-6 * executed,
        "{t4} vs {executed}"
    );
    assert!(truth.current.vortices.is_empty() && truth.current.grid.is_none());
    let still = track_length_m(&truth, track) / truth.speed_mps;
    assert!(
        (still - executed).abs() < 1e-6 * executed,
        "{still} vs {executed}"
    );
    // No track point is inside the ship at its truth time.
    let ship = truth.obstacles[0];
    for p in track {
        let (c, r) = ship.disc_at(p[2].as_f64().unwrap(), 1000.0);
        let d = (p[0].as_f64().unwrap() - c[0]).hypot(p[1].as_f64().unwrap() - c[1]);
        assert!(d > r, "{p} inside the ship");
    }

    // One plan per epoch, each from the vehicle's position then, warm started; a warm
    // start is not slower than a plan from scratch at the same budget over the mission,
    // nor at most epochs (measured: better or equal at 11 of 12), and at no epoch by more
    // than a cold start's luck in finding a better basin at this budget (seen: 69 s,
    // 0.30 %, at one epoch).
    let plans = m["plans"].as_array().unwrap();
    assert!(plans.len() >= 10, "{} plans", plans.len());
    let (mut warm_sum, mut cold_sum, mut warm_wins) = (0.0, 0.0, 0);
    for (k, p) in plans.iter().enumerate().skip(1) {
        assert_eq!(p["epoch_s"].as_f64().unwrap(), 1800.0 * k as f64);
        assert_eq!(p["warm_start"], true);
        let warm = p["predicted_arrival_s"].as_f64().unwrap();
        let cold = p["cold_predicted_arrival_s"]
            .as_f64()
            .unwrap_or(f64::INFINITY);
        assert!(
            warm <= cold * (1.0 + 5e-3),
            "plan {k}: warm {warm} vs cold {cold}"
        );
        if warm <= cold * (1.0 + 5e-4) {
            warm_wins += 1;
        }
        (warm_sum, cold_sum) = (warm_sum + warm, cold_sum + cold);
        assert_eq!(p["control_points"].as_array().unwrap().len(), 12);
    }
    assert!(
        4 * warm_wins >= 3 * (plans.len() - 1),
        "warm as good as cold at {warm_wins} of {} epochs",
        plans.len() - 1
    );
    assert!(warm_sum <= cold_sum, "{warm_sum} vs {cold_sum}");
    assert!(dir.path().join("mission.svg").exists() && dir.path().join("mission.png").exists());
}

#[test]
fn without_replanning_the_mission_is_the_plan_once_flight() {
    let dir = tempfile::tempdir().unwrap();
    let (o, m) = mission(dir.path(), &[]);
    // The mission failed in the truth: exit 3, as a plan without a feasible path.
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(m["failure"], "collision");
    assert_eq!(m["track"], m["once"]["track"]);
    assert_eq!(m["plans"].as_array().unwrap().len(), 1);
}

#[test]
fn bad_pairs_and_flags_are_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = std::fs::read_to_string(scenario("ship-truth")).unwrap();
    let other = d.join("slow-truth.toml");
    std::fs::write(&other, text.replace("speed_mps = 5.0", "speed_mps = 4.0")).unwrap();
    let f = scenario("ship-forecast");
    let o = asdplan(&[
        "mission",
        f.to_str().unwrap(),
        "--truth",
        other.to_str().unwrap(),
        "--out",
        d.join("x").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("slow-truth.toml") && err.contains("vehicle.speed_mps"),
        "{err}"
    );
    assert!(!d.join("x").exists());
    // A truth without the forecast's origin: the values as a reader writes them.
    let no_origin = d.join("no-origin.toml");
    std::fs::write(
        &no_origin,
        text.replace("origin_lonlat = [-70.0, 40.0]\n", ""),
    )
    .unwrap();
    let o = asdplan(&[
        "mission",
        f.to_str().unwrap(),
        "--truth",
        no_origin.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("domain.origin_lonlat`: expected the forecast's [-70, 40], got none"),
        "{err}"
    );

    for bad in ["0", "-5", "nan"] {
        let flag = format!("--replan-every={bad}");
        let (o, _) = mission(&d.join("y"), &[flag.as_str()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--replan-every"), "{err}");
    }

    // An infeasible first plan: a clear message, exit 3, nothing written.
    let walled = d.join("walled.toml");
    let forecast = std::fs::read_to_string(&f).unwrap();
    std::fs::write(
        &walled,
        forecast
            .replace("speed_mps = 5.0", "speed_mps = 5.0\n")
            .replace(
                "[[obstacles]]",
                "[current]\nbackground_mps = [-9.0, -9.0]\n\n[[obstacles]]",
            ),
    )
    .unwrap();
    let o = asdplan(&[
        "mission",
        walled.to_str().unwrap(),
        "--truth",
        walled.to_str().unwrap(),
        "--backend",
        "cpu",
        "--no-baseline",
        "--budget",
        "500",
        "--out",
        d.join("z").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("first plan"), "{err}");
    assert!(!d.join("z").exists());
}
