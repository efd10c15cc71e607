//! `asdplan export` and `plan`'s `path.geojson`: the files load in the parsers of their
//! formats (serde_json for GeoJSON, roxmltree for GPX) and S and D sit where MODEL.md §15's
//! projection puts them, to 1e-7 degrees.

use crate::asdplan;
use std::path::{Path, PathBuf};
use std::process::Output;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// §15 by hand: `lat = lat0 + (Y / R) 180 / pi`, `lon = lon0 + X / (R cos lat0) 180 / pi`.
fn lonlat(origin: [f64; 2], x_m: f64, y_m: f64) -> [f64; 2] {
    let r = 6_371_008.8;
    let d = 180.0 / std::f64::consts::PI;
    [
        origin[0] + x_m / (r * origin[1].to_radians().cos()) * d,
        origin[1] + y_m / r * d,
    ]
}

fn plan(dir: &Path, scenario: &str) -> PathBuf {
    let sc = root().join("scenarios").join(format!("{scenario}.toml"));
    plan_file(&sc, &dir.join(scenario), &[])
}

/// A quick plan of the scenario file `sc` (2,000 evaluations on the CPU, no baseline) into
/// `out`, with `extra` flags.
fn plan_file(sc: &Path, out: &Path, extra: &[&str]) -> PathBuf {
    let mut args = vec![
        "plan",
        sc.to_str().unwrap(),
        "--backend",
        "cpu",
        "--no-baseline",
        "--budget",
        "2000",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = asdplan(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out.to_owned()
}

fn export(result: &Path, format: &str, extra: &[&str]) -> (Output, String) {
    let mut args = vec!["export", result.to_str().unwrap(), "--format", format];
    args.extend_from_slice(extra);
    let o = asdplan(&args);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    (o, text)
}

#[test]
fn geojson_and_gpx_parse_and_put_s_and_d_on_the_projection() {
    let dir = tempfile::tempdir().unwrap();
    // double-gyre: an origin and a start time (GPX times); ship-forecast: an origin only.
    for (name, start, goal, origin, timed) in [
        (
            "double-gyre",
            [10.0, 20.0],
            [190.0, 75.0],
            [-70.0, 38.0],
            true,
        ),
        (
            "ship-forecast",
            [10.0, 10.0],
            [90.0, 90.0],
            [-70.0, 40.0],
            false,
        ),
    ] {
        let out = plan(dir.path(), name);
        let s = lonlat(origin, start[0] * 1000.0, start[1] * 1000.0);
        let d = lonlat(origin, goal[0] * 1000.0, goal[1] * 1000.0);
        let close = |q: &serde_json::Value, want: [f64; 2]| {
            (q[0].as_f64().unwrap() - want[0]).abs() < 1e-7
                && (q[1].as_f64().unwrap() - want[1]).abs() < 1e-7
        };
        // plan wrote path.geojson itself; export writes the same kind of file.
        for text in [
            std::fs::read_to_string(out.join("path.geojson")).unwrap(),
            export(&out.join("result.json"), "geojson", &[]).1,
        ] {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["type"], "FeatureCollection");
            let f = v["features"].as_array().unwrap();
            assert_eq!(f[0]["geometry"]["type"], "LineString");
            let coords = f[0]["geometry"]["coordinates"].as_array().unwrap();
            let times = f[0]["properties"]["arrival_times_s"].as_array().unwrap();
            assert_eq!(coords.len(), times.len());
            assert!(
                close(&coords[0], s) && close(coords.last().unwrap(), d),
                "{name}"
            );
            assert_eq!(f[1]["geometry"]["type"], "Point");
            assert!(close(&f[1]["geometry"]["coordinates"], s));
            assert!(close(&f[2]["geometry"]["coordinates"], d));
            assert_eq!(f[0]["properties"].get("start_time").is_some(), timed);
            // RFC 7946: longitude first, within range.
            assert!(coords.iter().all(|c| c[0].as_f64().unwrap().abs() <= 180.0));
        }

        let (o, gpx) = export(&out.join("result.json"), "gpx", &["--every-m", "2000"]);
        assert_eq!(o.status.code(), Some(0));
        let doc = roxmltree::Document::parse(&gpx).unwrap();
        let gpx_el = doc.root_element();
        assert_eq!(gpx_el.tag_name().name(), "gpx");
        assert_eq!(gpx_el.attribute("version"), Some("1.1"));
        assert_eq!(
            gpx_el.tag_name().namespace(),
            Some("http://www.topografix.com/GPX/1/1")
        );
        let pts: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("trkpt"))
            .collect();
        assert!(pts.len() >= 10, "{}", pts.len());
        let at = |n: &roxmltree::Node, k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
        let (p0, pn) = (&pts[0], pts.last().unwrap());
        assert!((at(p0, "lon") - s[0]).abs() < 1e-7 && (at(p0, "lat") - s[1]).abs() < 1e-7);
        assert!((at(pn, "lon") - d[0]).abs() < 1e-7 && (at(pn, "lat") - d[1]).abs() < 1e-7);
        let times: Vec<String> = doc
            .descendants()
            .filter(|n| n.has_tag_name("time"))
            .map(|n| n.text().unwrap().to_string())
            .collect();
        if timed {
            assert_eq!(times.len(), pts.len());
            assert_eq!(times[0], "2026-12-13T06:00:00.000Z");
        } else {
            assert!(times.is_empty());
        }
    }
}

#[test]
fn local_formats_and_thinning() {
    let dir = tempfile::tempdir().unwrap();
    let out = plan(dir.path(), "ship-forecast");
    let r = out.join("result.json");
    let (_, csv) = export(&r, "csv", &["--tolerance-m", "0"]);
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "lon,lat,x_m,y_m,eta_s,heading_deg");
    assert_eq!(rows.len(), 1 + 1154, "every point at tolerance 0");
    let (o, thin) = export(&r, "csv", &["--tolerance-m", "5"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(thin.lines().count() < 200, "{}", thin.lines().count());
    let f = out.join("w.moos");
    let o = asdplan(&[
        "export",
        r.to_str().unwrap(),
        "--format",
        "moos",
        "--out",
        f.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("within") && err.contains("m of the path"),
        "{err}"
    );
    let moos = std::fs::read_to_string(&f).unwrap();
    assert!(moos.contains("BHV_Waypoint") && moos.contains("points    = 10000.00,10000.00:"));
    assert!(
        moos.trim_end().ends_with(":90000.00,90000.00\n}")
            || moos.contains(":90000.00,90000.00\n}")
    );
    let (_, ros) = export(&r, "ros", &[]);
    assert!(ros.starts_with("header:\n") && ros.contains("frame_id: map"));
    assert!(ros.contains("position: {x: 10000.000, y: 10000.000, z: 0.0}"));
}

#[test]
fn geographic_exports_need_an_origin_and_bad_input_is_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = plan(dir.path(), "paper-open");
    let r = out.join("result.json");
    assert!(
        !out.join("path.geojson").exists(),
        "no origin, no path.geojson"
    );
    for format in ["geojson", "gpx"] {
        let (o, _) = export(&r, format, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("domain.origin_lonlat") && err.contains("result.json"),
            "{err}"
        );
    }
    // Local formats need none; CSV keeps its columns and leaves lon/lat empty.
    assert_eq!(export(&r, "moos", &[]).0.status.code(), Some(0));
    let (o, csv) = export(&r, "csv", &["--tolerance-m", "0"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "lon,lat,x_m,y_m,eta_s,heading_deg");
    // S of paper-open is (1, 1) cells of 1 km, at t = 0.
    assert!(
        rows[1].starts_with(",,1000.000,1000.000,0.000,"),
        "{}",
        rows[1]
    );
    assert_eq!(rows.len(), 1 + 1154);
    let (o, _) = export(&r, "csv", &["--every-m=-3"]);
    assert_eq!(o.status.code(), Some(2));
    let scen = root().join("scenarios/paper-open.toml");
    let (o, _) = export(&scen, "moos", &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not JSON"));
}

#[test]
fn the_graph_baselines_refined_path_exports_too() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("graph");
    let sc = root().join("scenarios/paper-fixed.toml");
    let o = asdplan(&[
        "plan",
        sc.to_str().unwrap(),
        "--algo",
        "graph",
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
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let refined = result["refined"]["path"].as_array().unwrap();
    let last = refined.last().unwrap();
    let (o, ros) = export(&out.join("result.json"), "ros", &["--tolerance-m", "0"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // One pose per point of the refined path, ending at D (60, 80) km.
    assert_eq!(ros.matches("position:").count(), refined.len());
    assert_eq!(last["x_m"].as_f64(), Some(60_000.0));
    assert!(
        ros.contains("position: {x: 60000.000, y: 80000.000, z: 0.0}"),
        "{ros}"
    );
}

/// A plan whose speed is a gene (MODEL.md §21) keeps its through-water speeds in every
/// format: GeoJSON's `speeds_mps`, GPX's extension (read by roxmltree in its namespace),
/// CSV's `speed_mps`, a comment per ROS pose and a MOOS leg per waypoint at its speed. A
/// thinned leg's speed is its through-water distance over its time: summed over the legs,
/// the thinned file covers the water the full path does.
#[test]
fn a_path_with_speed_genes_exports_its_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("speeds.toml");
    std::fs::write(
        &sc,
        "name = \"speeds\"\n[domain]\nwidth = 100.0\nheight = 100.0\norigin_lonlat = [-70.0, 38.0]\n\
         [vehicle]\nspeed_mps = 1.5\nspeed_range_mps = [0.5, 2.0]\n\
         [vehicle.power]\nhotel_w = 20.0\npropulsion_w = 100.0\n\
         [mission]\nstart = [10.0, 20.0]\ngoal = [80.0, 70.0]\n\
         [path]\ncontrol_points = 4\nknots = 200\n[current]\nbackground_mps = [0.3, -0.1]\n",
    )
    .unwrap();
    let out = plan_file(&sc, &dir.path().join("out"), &["--objective", "energy"]);
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    let planned = result["path"].as_array().unwrap();
    assert!(
        planned
            .iter()
            .all(|p| (0.5..=2.0).contains(&p["speed_mps"].as_f64().unwrap()))
    );
    // The least-energy speed hardly varies in a uniform current; speeds that do (0.5 to
    // 1.85 m/s from point to point) make a thinned leg's speed rule show.
    let mut varied = result.clone();
    for (i, p) in varied["path"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        p["speed_mps"] = serde_json::json!(0.5 + 0.15 * ((7 * i) % 10) as f64);
    }
    let r = out.join("varied.json");
    std::fs::write(&r, varied.to_string()).unwrap();
    let full: Vec<f64> = (varied["path"].as_array().unwrap().iter())
        .map(|p| p["speed_mps"].as_f64().unwrap())
        .collect();

    let csv_rows = |text: &str| -> Vec<Vec<f64>> {
        (text.lines().skip(1))
            .map(|l| l.split(',').skip(2).map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (_, csv) = export(&r, "csv", &["--tolerance-m", "0"]);
    assert!(csv.starts_with("lon,lat,x_m,y_m,eta_s,heading_deg,speed_mps\n"));
    let rows = csv_rows(&csv);
    for (row, v) in rows.iter().zip(&full) {
        assert!((row[4] - v).abs() < 1e-4, "{row:?} against {v}");
    }
    // The water covered: sum over legs of the leg's time and speed.
    let water =
        |rows: &[Vec<f64>]| -> f64 { rows.windows(2).map(|w| (w[1][2] - w[0][2]) * w[0][4]).sum() };
    let (_, thin) = export(&r, "csv", &["--tolerance-m", "50"]);
    let thin = csv_rows(&thin);
    assert!(
        thin.len() < rows.len() / 4,
        "{} of {}",
        thin.len(),
        rows.len()
    );
    let (a, b) = (water(&rows), water(&thin));
    assert!((a - b).abs() <= 1e-5 * a, "full {a} m, thinned {b} m");

    let (_, geojson) = export(&r, "geojson", &["--tolerance-m", "50"]);
    let v: serde_json::Value = serde_json::from_str(&geojson).unwrap();
    let props = &v["features"][0]["properties"];
    let speeds = props["speeds_mps"].as_array().unwrap();
    assert_eq!(
        speeds.len(),
        props["arrival_times_s"].as_array().unwrap().len()
    );
    assert_eq!(speeds.len(), thin.len());

    let (_, gpx) = export(&r, "gpx", &["--tolerance-m", "50"]);
    let doc = roxmltree::Document::parse(&gpx).unwrap();
    let ns = "urn:asdplan:gpx:1";
    let gpx_speeds: Vec<f64> = doc
        .descendants()
        .filter(|n| {
            n.tag_name().name() == "water_speed_mps" && n.tag_name().namespace() == Some(ns)
        })
        .map(|n| n.text().unwrap().parse().unwrap())
        .collect();
    assert_eq!(gpx_speeds.len(), thin.len());
    for (g, row) in gpx_speeds.iter().zip(&thin) {
        assert!((g - row[4]).abs() < 1e-4);
    }

    let (_, moos) = export(&r, "moos", &["--tolerance-m", "50"]);
    let legs: Vec<f64> = (moos.split("Behavior = BHV_Waypoint").skip(1))
        .map(|b| {
            let line = b
                .lines()
                .find(|l| l.trim_start().starts_with("speed"))
                .unwrap();
            line.split('=').nth(1).unwrap().trim().parse().unwrap()
        })
        .collect();
    assert_eq!(legs.len(), thin.len() - 1);
    for (leg, row) in legs.iter().zip(&thin) {
        assert!((leg - row[4]).abs() < 1e-4, "{leg} against {}", row[4]);
    }
    let (_, ros) = export(&r, "ros", &["--tolerance-m", "50"]);
    assert_eq!(
        ros.matches("# through-water speed from here").count(),
        thin.len()
    );
    assert_eq!(ros.matches("pose:").count(), thin.len());
}
