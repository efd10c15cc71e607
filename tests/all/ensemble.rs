//! Ensembles (MODEL.md §20) in `eval`: every path in every member of the five-member jet
//! forecast of `tests/data/ensemble` (scripts/make_ensemble.py). Each member's arrival time
//! is what `eval` gives on that member's file alone, bit for bit; the cost is the objective
//! of those times by §20's definitions, computed here; a path failing in any member fails
//! with the first such member's reason and index; members that do not share the grid or the
//! time axis, and an objective without an ensemble, are exit 2 naming them.

use std::path::{Path, PathBuf};

use crate::asdplan;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/ensemble")
}

/// `jet.toml` with its `[current.grid]` replaced by `grid` (TOML lines), in `dir`, its
/// files by absolute path.
fn scenario(dir: &Path, name: &str, grid: &str) -> PathBuf {
    let text = std::fs::read_to_string(data().join("jet.toml")).unwrap();
    let head = text.split("[current.grid]").next().unwrap();
    let p = dir.join(name);
    let abs = grid.replace("jet-", &format!("{}/jet-", data().display()));
    std::fs::write(&p, format!("{head}[current.grid]\n{abs}\n")).unwrap();
    p
}

fn eval(scenario: &Path, paths: &Path, extra: &[&str]) -> Vec<serde_json::Value> {
    let mut args = vec![
        "eval",
        scenario.to_str().unwrap(),
        paths.to_str().unwrap(),
        "--backend",
        "cpu",
    ];
    args.extend_from_slice(extra);
    let o = asdplan(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["results"].as_array().unwrap().clone()
}

/// Paths from S = (5, 5) to D = (55, 35) bent by `k` (four control points each), some
/// through member 3's core, whose jet is stronger than the vehicle.
fn paths(dir: &Path) -> PathBuf {
    let paths: Vec<Vec<[f64; 2]>> = (0..24)
        .map(|k| {
            let bend = (k as f64 - 12.0) * 1.5;
            (1..=4)
                .map(|j| {
                    let f = j as f64 / 5.0;
                    [5.0 + 50.0 * f + bend * 0.3, 5.0 + 30.0 * f - bend]
                })
                .collect()
        })
        .collect();
    let p = dir.join("paths.json");
    std::fs::write(&p, serde_json::json!({ "paths": paths }).to_string()).unwrap();
    p
}

#[test]
fn eval_costs_every_path_in_every_member_as_each_member_alone_does() {
    let dir = tempfile::tempdir().unwrap();
    let p = paths(dir.path());
    let members: Vec<String> = (0..5).map(|k| format!("\"jet-{k}.nc\"")).collect();
    let ens = scenario(
        dir.path(),
        "ens.toml",
        &format!("members = [{}]", members.join(", ")),
    );
    let results = eval(&ens, &p, &[]);
    let alone: Vec<Vec<serde_json::Value>> = (0..5)
        .map(|k| {
            let s = scenario(
                dir.path(),
                &format!("m{k}.toml"),
                &format!("file = \"jet-{k}.nc\""),
            );
            eval(&s, &p, &[])
        })
        .collect();
    let (mut failing, mut feasible) = (0, 0);
    for (i, r) in results.iter().enumerate() {
        let times: Vec<Option<f64>> = (r["members_s"].as_array().unwrap().iter())
            .map(|t| t.as_f64())
            .collect();
        for (k, t) in times.iter().enumerate() {
            // Bit for bit: the same evaluator on the same member.
            assert_eq!(
                *t,
                alone[k][i]["travel_time_s"].as_f64(),
                "path {i} member {k}"
            );
        }
        let first_failing = (0..5).find(|&k| alone[k][i]["feasible"] == false);
        match first_failing {
            Some(k) => {
                failing += 1;
                assert_eq!(r["feasible"], false);
                assert_eq!(r["member"], k, "path {i}");
                assert_eq!(r["reason"], alone[k][i]["reason"], "path {i}");
                assert!(r["cost_s"].is_null());
            }
            None => {
                feasible += 1;
                assert!(r["member"].is_null());
                let mut t: Vec<f64> = times.iter().map(|t| t.unwrap()).collect();
                let mean = t.iter().sum::<f64>() / 5.0;
                assert!((r["cost_s"].as_f64().unwrap() - mean).abs() <= 1e-9 * mean);
                // §20 by hand on five members: p50 the 3rd smallest, cvar80 the largest,
                // cvar50 the mean of the 3 largest, worst the largest.
                t.sort_by(f64::total_cmp);
                // Each objective's own run, on the first two feasible paths.
                if feasible > 2 {
                    continue;
                }
                for (objective, want) in [
                    ("p50", t[2]),
                    ("p10", t[0]),
                    ("worst", t[4]),
                    ("cvar80", t[4]),
                    ("cvar50", (t[2] + t[3] + t[4]) / 3.0),
                ] {
                    let got = &eval(&ens, &p, &["--objective", objective])[i];
                    let c = got["cost_s"].as_f64().unwrap();
                    assert!(
                        (c - want).abs() <= 1e-9 * want,
                        "{objective}: {c} vs {want}"
                    );
                }
            }
        }
    }
    assert!(
        failing >= 2 && feasible >= 2,
        "{failing} failing, {feasible} feasible"
    );

    // One member is the plain forecast, bit for bit.
    let one = scenario(dir.path(), "one.toml", "members = [\"jet-2.nc\"]");
    let plain = scenario(dir.path(), "plain.toml", "file = \"jet-2.nc\"");
    let (a, b) = (eval(&one, &p, &[]), eval(&plain, &p, &[]));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["cost_s"], y["cost_s"]);
        assert_eq!(x["reason"], y["reason"]);
    }
}

#[test]
fn members_off_the_grid_or_the_time_axis_and_misplaced_objectives_are_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = paths(dir.path());
    for (name, grid, key) in [
        (
            "grid.toml",
            "members = [\"jet-0.nc\", \"jet-1.nc\", \"jet-other-grid.nc\"]",
            "current.grid.members[2]",
        ),
        (
            "times.toml",
            "members = [\"jet-0.nc\", \"jet-other-times.nc\"]",
            "current.grid.members[1]",
        ),
        (
            "both.toml",
            "file = \"jet-0.nc\"\nmembers = [\"jet-1.nc\"]",
            "current.grid",
        ),
    ] {
        let s = scenario(dir.path(), name, grid);
        let o = asdplan(&["eval", s.to_str().unwrap(), p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(key) && !err.contains("panicked"),
            "{name}: {err}"
        );
    }
    let s = scenario(
        dir.path(),
        "times2.toml",
        "members = [\"jet-0.nc\", \"jet-other-times.nc\"]",
    );
    let o = asdplan(&["eval", s.to_str().unwrap(), p.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("time axis") && err.contains("jet-other-times.nc"),
        "{err}"
    );
    // An objective without an ensemble, and one that is not §20's.
    let plain = scenario(dir.path(), "plain.toml", "file = \"jet-0.nc\"");
    let ens = scenario(
        dir.path(),
        "ens.toml",
        "members = [\"jet-0.nc\", \"jet-1.nc\"]",
    );
    for (s, objective, says) in [
        (&plain, "p90", "not an ensemble"),
        (&ens, "p100", "pQ or cvarQ"),
        (&ens, "median", "pQ or cvarQ"),
    ] {
        let o = asdplan(&[
            "eval",
            s.to_str().unwrap(),
            p.to_str().unwrap(),
            "--objective",
            objective,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    }
    // On an ensemble, the objective is a statistic of the members' times.
    for objective in ["time", "energy"] {
        let o = asdplan(&["plan", ens.to_str().unwrap(), "--objective", objective]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("mean, worst, pQ or cvarQ"), "{err}");
    }
    let o = asdplan(&["plan", plain.to_str().unwrap(), "--objective", "worst"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not an ensemble"), "{err}");
    // What cannot take an ensemble says so.
    let o = asdplan(&["plan", ens.to_str().unwrap(), "--algo", "graph"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("current.grid.members"), "{err}");
}

/// `plan` on `scenario` with `extra` flags: its result.json.
fn plan(dir: &Path, scenario: &Path, name: &str, extra: &[&str]) -> serde_json::Value {
    let out = dir.join(name);
    let mut args = vec![
        "plan",
        scenario.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = asdplan(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap()
}

/// MODEL.md §20's Done-when: on the five-member jet, `--objective mean` beats every
/// member's own optimal plan in the mean over the members, and `--objective worst` beats
/// all of them in the worst member; every plan re-timed member by member by `eval` on that
/// member's file alone. The ensemble block's arrival times are those re-timings at 1e-9,
/// and its statistics §20's of them.
#[test]
fn ensemble_plans_beat_every_members_own_plan_in_their_objective() {
    let dir = tempfile::tempdir().unwrap();
    let ens = scenario(dir.path(), "jet.toml", &members(5));
    let alone: Vec<PathBuf> = (0..5)
        .map(|k| {
            let grid = format!("file = \"jet-{k}.nc\"");
            scenario(dir.path(), &format!("jet-{k}.toml"), &grid)
        })
        .collect();
    let mut plans: Vec<(String, serde_json::Value)> = (alone.iter().enumerate())
        .map(|(k, s)| {
            (
                format!("own-{k}"),
                plan(dir.path(), s, &format!("own-{k}"), &[]),
            )
        })
        .collect();
    for objective in ["mean", "worst"] {
        let r = plan(dir.path(), &ens, objective, &["--objective", objective]);
        plans.push((objective.into(), r));
    }
    // Each plan's time in each member, by eval on the member alone.
    let paths: Vec<&serde_json::Value> =
        plans.iter().map(|p| &p.1["control_points_cells"]).collect();
    let file = dir.path().join("plans.json");
    std::fs::write(&file, serde_json::json!({ "paths": paths }).to_string()).unwrap();
    let times: Vec<Vec<f64>> = (alone.iter())
        .map(|s| {
            (eval(s, &file, &[]).iter())
                .map(|r| r["cost_s"].as_f64().unwrap_or(f64::INFINITY))
                .collect()
        })
        .collect();
    let of = |i: usize| -> (f64, f64) {
        let t: Vec<f64> = times.iter().map(|m| m[i]).collect();
        (
            t.iter().sum::<f64>() / 5.0,
            t.iter().copied().fold(0.0, f64::max),
        )
    };
    let (mean_plan, worst_plan) = (of(5), of(6));
    for k in 0..5 {
        let (mean, worst) = of(k);
        assert!(
            mean_plan.0 < mean,
            "own plan of member {k}: mean {mean} <= {mean_plan:?}"
        );
        assert!(
            worst_plan.1 < worst,
            "own plan of member {k}: worst {worst} <= {worst_plan:?}"
        );
    }
    for (i, (name, r)) in plans.iter().enumerate().skip(5) {
        let e = &r["ensemble"];
        assert_eq!(e["members"], 5, "{name}");
        assert_eq!(e["objective"], name.as_str());
        let arrival: Vec<f64> = (e["arrival_s"].as_array().unwrap().iter())
            .map(|t| t.as_f64().unwrap())
            .collect();
        for (k, t) in arrival.iter().enumerate() {
            let want = times[k][i];
            assert!(
                (t - want).abs() <= 1e-9 * want,
                "{name} member {k}: {t} vs {want}"
            );
        }
        let mut sorted = arrival.clone();
        sorted.sort_by(f64::total_cmp);
        let mean = arrival.iter().sum::<f64>() / 5.0;
        // §20: p10 = the ceil(0.5) = 1st smallest, p50 the 3rd, p90 the ceil(4.5) = 5th.
        for (key, want) in [
            ("mean_s", mean),
            ("p10_s", sorted[0]),
            ("p50_s", sorted[2]),
            ("p90_s", sorted[4]),
            ("worst_s", sorted[4]),
        ] {
            assert_eq!(e[key].as_f64(), Some(want), "{name} {key}");
        }
        let cost = if name == "mean" { mean } else { sorted[4] };
        assert_eq!(r["best_cost_s"].as_f64(), Some(cost), "{name}");
        assert_eq!(r["travel_time_s"].as_f64(), Some(cost), "{name}");
        assert!(e["by_deadline"].is_null(), "{name}: no deadline, no share");
    }
}

/// `members = [...]` of the first `n` members.
fn members(n: usize) -> String {
    let files: Vec<String> = (0..n).map(|k| format!("\"jet-{k}.nc\"")).collect();
    format!("members = [{}]", files.join(", "))
}

/// With `mission.deadline_s`, a member arriving late does not make the plan infeasible
/// (MODEL.md §20 counts the members against the deadline): `by_deadline` is the share of
/// the arrival times within it.
#[test]
fn an_ensemble_plan_reports_the_share_of_members_by_the_deadline() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario(dir.path(), "a.toml", &members(5))).unwrap();
    let with = text.replace("[path]", "deadline_s = 25000.0\n\n[path]");
    let s = dir.path().join("deadline.toml");
    std::fs::write(&s, with).unwrap();
    let r = plan(
        dir.path(),
        &s,
        "p50",
        &["--objective", "p50", "--budget", "6000"],
    );
    assert_eq!(r["feasible"], true);
    let e = &r["ensemble"];
    let arrival: Vec<f64> = (e["arrival_s"].as_array().unwrap().iter())
        .map(|t| t.as_f64().unwrap())
        .collect();
    let by = arrival.iter().filter(|&&t| t <= 25000.0).count();
    assert!(
        by > 0 && by < 5,
        "the deadline splits the members: {arrival:?}"
    );
    assert_eq!(e["by_deadline"].as_f64(), Some(by as f64 / 5.0));
    assert_eq!(e["objective"], "p50");
}

/// The fixture `name` of tests/data/grids with its `current.grid.file` line replaced by
/// `grid` (files of tests/data/ensemble/layouts, by absolute path), in `dir`.
fn layout_scenario(dir: &Path, name: &str, tag: &str, grid: &str) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join(format!("tests/data/grids/{name}.toml"))).unwrap();
    let line = format!("file = \"{name}.nc\"");
    assert!(text.contains(&line), "{name}.toml names its file");
    let layouts = root.join("tests/data/ensemble/layouts");
    let abs = grid.replace("@", &format!("{}/", layouts.display()));
    let p = dir.join(format!("{name}-{tag}.toml"));
    std::fs::write(&p, text.replace(&line, &abs)).unwrap();
    p
}

/// MODEL.md §20's reading, in every layout: one file whose velocities have a member
/// dimension (a `realization` coordinate at position 0 on a geographic grid; `member`
/// at 1 on a projected one; `number` last on a curvilinear one; `ensemble_member` at 2 on a
/// C-grid, after the s-levels) gives what the members as separate files give, byte for
/// byte, under every objective; each member is that member's file alone, and the first
/// member (the fixture's own values) is the fixture itself. The files are written by
/// scripts/make_member_files.py with netCDF4 from the fixtures.
#[test]
fn a_member_dimension_in_any_position_and_a_members_list_give_identical_results() {
    let dir = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for name in ["cmems", "lcc-east", "curvilinear", "croco"] {
        let paths = root.join(format!("tests/data/grids/{name}.paths.json"));
        let one = layout_scenario(dir.path(), name, "dim", "file = \"@NAME-members.nc\"");
        let one = rename(&one, name);
        let list = format!("members = [\"@{name}-0.nc\", \"@{name}-1.nc\", \"@{name}-2.nc\"]");
        let list = layout_scenario(dir.path(), name, "list", &list);
        let info = asdplan(&[
            "grid-info",
            &format!(
                "{}/{name}-members.nc",
                root.join("tests/data/ensemble/layouts").display()
            ),
            "--json",
        ]);
        let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
        assert_eq!(
            info["members"][1], 3,
            "{name}: grid-info counts the members"
        );
        for objective in ["mean", "worst", "p50", "cvar60"] {
            let a = eval(&one, &paths, &["--objective", objective]);
            let b = eval(&list, &paths, &["--objective", objective]);
            assert_eq!(
                a, b,
                "{name} {objective}: the member dimension against the list"
            );
            assert!(
                a.iter().any(|r| r["feasible"] == true),
                "{name}: a feasible path"
            );
        }
        let all = eval(&one, &paths, &[]);
        for k in 0..3 {
            let alone = layout_scenario(
                dir.path(),
                name,
                &format!("m{k}"),
                &format!("file = \"@{name}-{k}.nc\""),
            );
            let each = eval(&alone, &paths, &[]);
            for (r, e) in all.iter().zip(&each) {
                assert_eq!(r["members_s"][k], e["travel_time_s"], "{name} member {k}");
            }
            if k == 0 {
                let fixture = root.join(format!("tests/data/grids/{name}.toml"));
                assert_eq!(
                    each,
                    eval(&fixture, &paths, &[]),
                    "{name}: member 0 is the fixture"
                );
            }
        }
    }
}

/// A members list whose file has a member dimension of its own is exit 2 naming both.
#[test]
fn a_members_list_of_files_with_member_dimensions_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let list = "members = [\"@cmems-members.nc\", \"@cmems-0.nc\"]";
    let s = layout_scenario(dir.path(), "cmems", "nested", list);
    let paths = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids/cmems.paths.json");
    let o = asdplan(&["eval", s.to_str().unwrap(), paths.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("current.grid.members") && err.contains("member dimension `ens`"),
        "{err}"
    );
}

/// `p` with `NAME` in its text replaced by `name`.
fn rename(p: &Path, name: &str) -> PathBuf {
    let text = std::fs::read_to_string(p).unwrap().replace("NAME", name);
    std::fs::write(p, text).unwrap();
    p.to_path_buf()
}

/// `mission --truth-member 3 --hold-out` plans on the four other members and flies in
/// member 3: the plan's prediction is the mean of its times in members 0, 1, 2 and 4, and
/// the flight arrives when `eval` on member 3's file alone says; `--truth-member` on a
/// plain forecast, or out of range, is exit 2.
#[test]
fn a_mission_flies_in_a_held_out_member() {
    let dir = tempfile::tempdir().unwrap();
    let ens = scenario(dir.path(), "jet.toml", &members(5));
    let out = dir.path().join("m");
    let o = asdplan(&[
        "mission",
        ens.to_str().unwrap(),
        "--truth-member",
        "3",
        "--hold-out",
        "--budget",
        "6000",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("mission.json")).unwrap()).unwrap();
    assert!(
        m["truth"]["grid_file"]
            .as_str()
            .unwrap()
            .ends_with("jet-3.nc")
    );
    let plan = &m["plans"][0];
    let file = dir.path().join("plan.json");
    let paths = serde_json::json!({ "paths": [plan["control_points"]] });
    std::fs::write(&file, paths.to_string()).unwrap();
    let time = |k: usize| {
        let s = scenario(
            dir.path(),
            &format!("jet-{k}.toml"),
            &format!("file = \"jet-{k}.nc\""),
        );
        eval(&s, &file, &[])[0]["travel_time_s"].as_f64().unwrap()
    };
    let predicted = [0, 1, 2, 4].iter().map(|&k| time(k)).sum::<f64>() / 4.0;
    let got = plan["predicted_time_s"].as_f64().unwrap();
    assert!(
        (got - predicted).abs() <= 1e-9 * predicted,
        "{got} vs {predicted}"
    );
    let flown = m["once"]["executed_time_s"].as_f64().unwrap();
    let alone = time(3);
    assert!((flown - alone).abs() <= 1e-6 * alone, "{flown} vs {alone}");
    let plain = scenario(dir.path(), "plain.toml", "file = \"jet-0.nc\"");
    for (s, k, says) in [
        (&plain, "0", "not an ensemble"),
        (&ens, "5", "members 0..4"),
    ] {
        let o = asdplan(&["mission", s.to_str().unwrap(), "--truth-member", k]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(says), "{err}");
    }
}

/// `montecarlo --over-members` flies every run's best path in each member: a run's
/// arrivals there average to its best cost (the runs minimise the mean), and members.csv
/// counts every run in every member; an ensemble without the flag is exit 2.
#[test]
fn a_study_over_members_flies_every_run_in_each_member() {
    let dir = tempfile::tempdir().unwrap();
    let ens = scenario(dir.path(), "jet.toml", &members(3));
    let out = dir.path().join("mc");
    let args = |over: bool| {
        let mut v = vec![
            "montecarlo".to_string(),
            ens.display().to_string(),
            "--runs".into(),
            "2".into(),
            "--algos".into(),
            "qpso".into(),
            "--schemes".into(),
            "asd".into(),
            "--pop".into(),
            "20".into(),
            "--iters".into(),
            "20".into(),
            "--quiet".into(),
            "--out".into(),
            out.display().to_string(),
        ];
        if over {
            v.push("--over-members".into());
        }
        v
    };
    let refs = |v: &[String]| asdplan(&v.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    let o = refs(&args(false));
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = refs(&args(true));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    for line in runs.lines() {
        let r: serde_json::Value = serde_json::from_str(line).unwrap();
        let m: Vec<f64> = (r["members_s"].as_array().unwrap().iter())
            .map(|t| t.as_f64().unwrap())
            .collect();
        assert_eq!(m.len(), 3);
        let best = r["best_cost_s"].as_f64().unwrap();
        let mean = m.iter().sum::<f64>() / 3.0;
        assert!((best - mean).abs() <= 1e-9 * best, "{best} vs {mean}");
    }
    let csv = std::fs::read_to_string(out.join("members.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.contains(",2,2,")), "{csv}");
}

#[test]
fn bench_times_every_member_and_refuses_the_level_set_on_an_ensemble() {
    let jet = data().join("jet.toml");
    let jet = jet.to_str().unwrap();
    let o = asdplan(&[
        "bench",
        "--backend",
        "cpu",
        "--pop",
        "64",
        "--reps",
        "1",
        "--json",
        "--scenario",
        jet,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let row = &v["results"][0];
    assert_eq!(row["members"], 5);
    let (pps, mps) = (
        row["paths_per_s"].as_f64().unwrap(),
        row["member_paths_per_s"].as_f64().unwrap(),
    );
    assert!(pps > 0.0 && (mps / pps - 5.0).abs() < 1e-9, "{pps} {mps}");
    let o = asdplan(&["bench", "--algo", "levelset", "--scenario", jet]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("current.grid.members") && err.contains("bench --algo levelset"),
        "{err}"
    );
}

/// A 3-D ensemble (MODEL.md §19, §20): a z-level forecast whose velocity has a member
/// dimension between time and depth gives what its members as files give, byte for byte;
/// each member's arrival is its file's alone, every level its own; member 0 is the
/// fixture; and a plan on it minimises the members' mean, confirmed member by member.
#[test]
fn a_3d_ensemble_of_z_level_forecasts_is_each_member_alone() {
    let dir = tempfile::tempdir().unwrap();
    let name = "zlevel-tide";
    // Paths from S = (10, 50) at 20 m to D = (70, 55) at 150 m, bent and at varied depths.
    let paths: Vec<Vec<[f64; 3]>> = (0..16)
        .map(|k| {
            let bend = (k as f64 - 8.0) * 2.0;
            (1..=4)
                .map(|j| {
                    let f = j as f64 / 5.0;
                    let z = 20.0 + 130.0 * f + 40.0 * ((k + j) as f64).sin();
                    [10.0 + 60.0 * f, 50.0 + 5.0 * f + bend, z]
                })
                .collect()
        })
        .collect();
    let paths_file = dir.path().join("paths3.json");
    std::fs::write(
        &paths_file,
        serde_json::json!({ "paths": paths }).to_string(),
    )
    .unwrap();
    let one = layout_scenario(
        dir.path(),
        name,
        "dim",
        "file = \"@zlevel-tide-members.nc\"",
    );
    let list = "members = [\"@zlevel-tide-0.nc\", \"@zlevel-tide-1.nc\", \"@zlevel-tide-2.nc\"]";
    let list = layout_scenario(dir.path(), name, "list", list);
    let all = eval(&one, &paths_file, &["--objective", "worst"]);
    assert_eq!(all, eval(&list, &paths_file, &["--objective", "worst"]));
    assert!(all.iter().filter(|r| r["feasible"] == true).count() >= 4);
    for k in 0..3 {
        let alone = layout_scenario(
            dir.path(),
            name,
            &format!("m{k}"),
            &format!("file = \"@zlevel-tide-{k}.nc\""),
        );
        let each = eval(&alone, &paths_file, &[]);
        for (r, e) in all.iter().zip(&each) {
            assert_eq!(r["members_s"][k], e["travel_time_s"], "member {k}");
        }
        if k == 0 {
            let fixture = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join(format!("tests/data/grids/{name}.toml"));
            assert_eq!(each, eval(&fixture, &paths_file, &[]), "member 0");
        }
    }
    // The members differ, so the test tells them apart.
    let spread = all.iter().find(|r| r["feasible"] == true).unwrap();
    let times: Vec<f64> = (0..3)
        .map(|k| spread["members_s"][k].as_f64().unwrap())
        .collect();
    assert!(times[0] != times[1] && times[1] != times[2], "{times:?}");
    // A member on another time axis (the steady z-level fixture) is exit 2 naming it.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let bad = format!(
        "members = [\"@zlevel-tide-0.nc\", \"{}\"]",
        root.join("tests/data/grids/zlevel.nc").display()
    );
    let bad = layout_scenario(dir.path(), name, "bad", &bad);
    let o = asdplan(&["eval", bad.to_str().unwrap(), paths_file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("current.grid.members[1]") && err.contains("time axis"),
        "{err}"
    );
    let r = plan(dir.path(), &one, "z", &["--budget", "6000"]);
    let e = &r["ensemble"];
    assert_eq!(e["members"], 3);
    assert_eq!(e["member"], serde_json::Value::Null);
    let mean = e["mean_s"].as_f64().unwrap();
    assert!((mean - r["best_cost_s"].as_f64().unwrap()).abs() <= 1e-6 * mean);
}
