//! CF grid mappings (MODEL.md §17) against pyproj: `scripts/proj_reference.py` builds each
//! projection with pyproj's own `CRS.from_cf`, so both the CF-to-PROJ table and the
//! projection formulas are checked, within 1e-3 m and 1e-8 degrees.

use crate::asdplan;
use std::io::Write;
use std::process::{Command, Stdio};

use asdplan::model::mapping::{CfValue, Defined, Mapping};
use serde_json::{Value, json};

/// The cases: CF attributes (every supported projection, every figure of the earth) and
/// points in the region each is made for.
fn cases() -> Vec<(Value, Vec<[f64; 2]>)> {
    let wgs84 = json!({"semi_major_axis": 6378137.0, "inverse_flattening": 298.257223563});
    let with = |mut v: Value, figure: &Value| {
        for (k, x) in figure.as_object().unwrap() {
            v[k] = x.clone();
        }
        v
    };
    let norway = vec![[5.0, 60.0], [15.3, 68.9], [-2.0, 58.5], [30.0, 71.0]];
    let europe = vec![[10.0, 52.0], [-5.0, 40.0], [25.0, 63.0]];
    let usa = vec![[-96.0, 40.0], [-120.0, 35.0], [-75.0, 45.0]];
    vec![
        (
            with(
                json!({"grid_mapping_name": "polar_stereographic",
                       "latitude_of_projection_origin": 90.0,
                       "straight_vertical_longitude_from_pole": 70.0,
                       "standard_parallel": 60.0,
                       "false_easting": 3192800.0, "false_northing": 1784000.0}),
                &wgs84,
            ),
            norway.clone(),
        ),
        (
            json!({"grid_mapping_name": "polar_stereographic",
                   "latitude_of_projection_origin": -90.0,
                   "straight_vertical_longitude_from_pole": 0.0,
                   "scale_factor_at_projection_origin": 0.97276901289,
                   "earth_radius": 6371000.0}),
            vec![[0.0, -70.0], [120.0, -65.5], [-60.0, -80.0]],
        ),
        (
            with(
                json!({"grid_mapping_name": "stereographic",
                       "latitude_of_projection_origin": 52.0,
                       "longitude_of_projection_origin": 5.0,
                       "scale_factor_at_projection_origin": 0.9999,
                       "false_easting": 155000.0, "false_northing": 463000.0}),
                &json!({"semi_major_axis": 6377397.155, "inverse_flattening": 299.1528128}),
            ),
            europe.clone(),
        ),
        (
            with(
                json!({"grid_mapping_name": "lambert_conformal_conic",
                       "standard_parallel": [33.0, 45.0],
                       "latitude_of_projection_origin": 23.0,
                       "longitude_of_central_meridian": -96.0}),
                &json!({"semi_major_axis": 6378137.0, "semi_minor_axis": 6356752.314140356}),
            ),
            usa.clone(),
        ),
        (
            json!({"grid_mapping_name": "lambert_conformal_conic",
                   "standard_parallel": 25.0,
                   "latitude_of_projection_origin": 25.0,
                   "longitude_of_central_meridian": 265.0,
                   "earth_radius": 6371229.0}),
            usa.clone(),
        ),
        (
            with(
                json!({"grid_mapping_name": "transverse_mercator",
                       "latitude_of_projection_origin": 0.0,
                       "longitude_of_central_meridian": 9.0,
                       "scale_factor_at_central_meridian": 0.9996,
                       "false_easting": 500000.0, "false_northing": 0.0}),
                &wgs84,
            ),
            vec![[9.0, 55.0], [7.5, 47.0], [11.2, 61.3]],
        ),
        (
            with(
                json!({"grid_mapping_name": "mercator",
                       "longitude_of_projection_origin": -70.0,
                       "standard_parallel": 35.0}),
                &wgs84,
            ),
            vec![[-70.0, 35.0], [-60.5, 20.0], [-75.0, 44.0]],
        ),
        (
            json!({"grid_mapping_name": "mercator",
                   "longitude_of_projection_origin": 10.0,
                   "scale_factor_at_projection_origin": 1.0,
                   "earth_radius": 6378137.0}),
            vec![[10.0, 0.0], [12.5, -20.0], [5.0, 30.0]],
        ),
        (
            with(
                json!({"grid_mapping_name": "lambert_azimuthal_equal_area",
                       "latitude_of_projection_origin": 52.0,
                       "longitude_of_projection_origin": 10.0,
                       "false_easting": 4321000.0, "false_northing": 3210000.0}),
                &json!({"semi_major_axis": 6378137.0, "inverse_flattening": 298.257222101}),
            ),
            europe.clone(),
        ),
        (
            with(
                json!({"grid_mapping_name": "albers_conical_equal_area",
                       "standard_parallel": [29.5, 45.5],
                       "latitude_of_projection_origin": 23.0,
                       "longitude_of_central_meridian": -96.0}),
                &wgs84,
            ),
            usa,
        ),
    ]
}

fn cf_value(v: &Value) -> Option<CfValue> {
    match v {
        Value::String(s) => Some(CfValue::Text(s.clone())),
        Value::Number(x) => Some(CfValue::Numbers(vec![x.as_f64()?])),
        Value::Array(a) => Some(CfValue::Numbers(
            a.iter().filter_map(Value::as_f64).collect(),
        )),
        _ => None,
    }
}

fn pyproj(input: &Value) -> Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/proj_reference.py");
    let mut child = Command::new("python3")
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3 runs (the reference needs python3 with pyproj; .ci/run installs it)");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "scripts/proj_reference.py failed (pip install pyproj): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn every_supported_mapping_matches_pyproj_within_a_millimetre_and_1e_8_degrees() {
    let cases = cases();
    let mut input = Vec::new();
    let mut ours = Vec::new();
    for (attrs, points) in &cases {
        let get = |k: &str| attrs.get(k).and_then(cf_value);
        let Defined::Projected(m) = Mapping::from_cf(&get).unwrap() else {
            panic!("{attrs} is projected")
        };
        let xy: Vec<[f64; 2]> = points.iter().map(|&q| m.forward(q).unwrap()).collect();
        // Inverse at points 10 km off the forward ones, so it is not only a round trip.
        let probes: Vec<[f64; 2]> = xy.iter().map(|p| [p[0] + 1e4, p[1] - 7e3]).collect();
        let ll: Vec<[f64; 2]> = probes.iter().map(|&p| m.inverse(p).unwrap()).collect();
        input.push(json!({"cf": attrs, "lonlat": points, "xy": probes}));
        ours.push((m, xy, ll));
    }
    let want = pyproj(&Value::Array(input));
    for ((m, xy, ll), w) in ours.iter().zip(want.as_array().unwrap()) {
        for (a, b) in xy.iter().zip(w["xy"].as_array().unwrap()) {
            let b = [b[0].as_f64().unwrap(), b[1].as_f64().unwrap()];
            let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
            assert!(
                d < 1e-3,
                "{}: forward {a:?} vs pyproj {b:?}",
                m.definition()
            );
        }
        for (a, b) in ll.iter().zip(w["lonlat"].as_array().unwrap()) {
            let b = [b[0].as_f64().unwrap(), b[1].as_f64().unwrap()];
            let dlon = ((a[0] - b[0] + 540.0).rem_euclid(360.0) - 180.0).abs();
            let d = dlon.max((a[1] - b[1]).abs());
            assert!(
                d < 1e-8,
                "{}: inverse {a:?} vs pyproj {b:?}",
                m.definition()
            );
        }
    }
}

#[test]
fn a_producers_proj_string_matches_pyproj() {
    let def = "+proj=stere +ellps=WGS84 +lat_0=90.0 +lat_ts=60.0 +x_0=3192800 +y_0=1784000 \
               +lon_0=70";
    let m = Mapping::from_proj(def, "test").unwrap();
    let points = [[5.0, 60.0], [15.3, 68.9]];
    let xy: Vec<[f64; 2]> = points.iter().map(|&q| m.forward(q).unwrap()).collect();
    let want = pyproj(&json!([{"proj": def, "lonlat": points, "xy": xy}]));
    for (a, b) in xy.iter().zip(want[0]["xy"].as_array().unwrap()) {
        assert!((a[0] - b[0].as_f64().unwrap()).abs() < 1e-3);
        assert!((a[1] - b[1].as_f64().unwrap()).abs() < 1e-3);
    }
    for (a, b) in points.iter().zip(want[0]["lonlat"].as_array().unwrap()) {
        assert!((a[0] - b[0].as_f64().unwrap()).abs() < 1e-8);
        assert!((a[1] - b[1].as_f64().unwrap()).abs() < 1e-8);
    }
}

const NORKYST_PROJ: &str =
    "+proj=stere +ellps=WGS84 +lat_0=90.0 +lat_ts=60.0 +x_0=3192800 +y_0=1784000 +lon_0=70";

#[test]
fn a_mapped_grid_places_lon_lat_through_its_projection() {
    use asdplan::Scenario;
    use asdplan::model::geo::Georef;
    let data = |n: &str| {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/grids")
            .join(n)
    };
    // norkyst.toml gives cell (0, 0) as [5, 60]: pyproj puts it at these X/Y.
    let want = pyproj(&json!([{"proj": NORKYST_PROJ, "lonlat": [[5.0, 60.0]], "xy": []}]));
    let want = [
        want[0]["xy"][0][0].as_f64().unwrap(),
        want[0]["xy"][0][1].as_f64().unwrap(),
    ];
    let s = Scenario::load(&data("norkyst.toml")).unwrap();
    let g = s.current.grid.as_ref().unwrap();
    assert!(g.origin.mapping.is_some() && !g.origin.rotated);
    assert!(
        (g.origin.origin_xy[0] - want[0]).abs() < 1e-3,
        "{:?}",
        g.origin.origin_xy
    );
    assert!((g.origin.origin_xy[1] - want[1]).abs() < 1e-3);
    assert!(matches!(s.georef, Some(Georef::Mapped { .. })));
    // The start, goal and obstacle were written as the lon/lat of cells (1.5, 2), (38, 27.5)
    // and (25, 8) (pyproj, to 1e-6 degrees: 0.1 m, under 2e-4 cells).
    let near = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).abs() < 2e-4 && (p[1] - q[1]).abs() < 2e-4;
    assert!(near(s.start, [1.5, 2.0]), "{:?}", s.start);
    assert!(near(s.goal, [38.0, 27.5]), "{:?}", s.goal);
    assert!(
        near(s.obstacles[0].center, [25.0, 8.0]),
        "{:?}",
        s.obstacles[0].center
    );
    // Eastward/northward components are turned onto the grid; x/y ones are not.
    let l = Scenario::load(&data("lcc-east.toml")).unwrap();
    let lg = l.current.grid.as_ref().unwrap();
    assert!(lg.origin.rotated && lg.origin.origin_xy == [1767872.5, 2102300.6]);
    assert!(near(l.start, [2.0, 1.5]), "{:?}", l.start);
}

#[test]
fn exports_of_a_plan_on_a_mapped_grid_are_the_projections_inverse() {
    let dir = tempfile::tempdir().unwrap();
    let sc = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids/norkyst.toml");
    let out = dir.path().join("plan");
    let o = asdplan(&[
        "plan",
        sc.to_str().unwrap(),
        "--backend",
        "cpu",
        "--no-baseline",
        "--budget",
        "1500",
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
    let result = out.join("result.json");
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    assert_eq!(r["settings"]["scenario"]["proj"], NORKYST_PROJ);
    let o = asdplan(&["export", result.to_str().unwrap(), "--format", "geojson"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let gj: Value = serde_json::from_slice(&o.stdout).unwrap();
    let coords = gj["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let first = [
        coords[0][0].as_f64().unwrap(),
        coords[0][1].as_f64().unwrap(),
    ];
    let last = coords.last().unwrap();
    let last = [last[0].as_f64().unwrap(), last[1].as_f64().unwrap()];
    // S and D go back to the lon/lat the scenario gave (a round trip through the mapping).
    assert!(
        (first[0] - 4.983092).abs() < 1e-9 && (first[1] - 60.01583).abs() < 1e-9,
        "{first:?}"
    );
    assert!(
        (last[0] - 4.871436).abs() < 1e-9 && (last[1] - 60.330922).abs() < 1e-9,
        "{last:?}"
    );
    // The CSV's headings are true bearings: the first leg's matches the bearing of its
    // two points' lon/lat (the grid's +Y is 65 degrees from north here).
    let o = asdplan(&[
        "export",
        result.to_str().unwrap(),
        "--format",
        "csv",
        "--tolerance-m",
        "0",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let (a, b) = (&rows[0], &rows[1]);
    let bearing = ((b[0] - a[0]) * a[1].to_radians().cos())
        .atan2(b[1] - a[1])
        .to_degrees()
        .rem_euclid(360.0);
    let d = ((a[5] - bearing + 540.0).rem_euclid(360.0) - 180.0).abs();
    assert!(d < 0.5, "csv heading {} vs lon/lat bearing {bearing}", a[5]);
    let grid = (b[2] - a[2])
        .atan2(b[3] - a[3])
        .to_degrees()
        .rem_euclid(360.0);
    assert!(((grid - bearing + 540.0).rem_euclid(360.0) - 180.0).abs() > 30.0);
}

#[test]
fn bad_grid_mappings_are_exit_2_errors_naming_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let grids = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/grids");
    let base = std::fs::read_to_string(grids.join("norkyst.toml")).unwrap();
    let paths = grids.join("norkyst.paths.json");
    let file = |name: &str| format!("{:?}", grids.join(name).display().to_string());
    let run = |toml: String, needles: &[&str]| {
        let sc = dir.path().join("s.toml");
        std::fs::write(&sc, toml).unwrap();
        let o = asdplan(&[
            "eval",
            sc.to_str().unwrap(),
            paths.to_str().unwrap(),
            "--backend",
            "cpu",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(!err.contains("panicked") && err.contains("s.toml"), "{err}");
        for n in needles {
            assert!(err.contains(n), "`{n}` missing from: {err}");
        }
    };
    let with = |f: &str| base.replace("\"norkyst.nc\"", &file(f));
    run(
        with("bad/gm_missing.nc"),
        &["variable `u`", "grid_mapping names `crs`"],
    );
    run(
        with("bad/gm_unknown.nc"),
        &[
            "variable `projection`",
            "rotated_latitude_longitude",
            "supported: polar_stereographic",
        ],
    );
    run(
        with("bad/gm_proj.nc"),
        &["variable `projection`", "attribute `proj4`", "+proj=bogus"],
    );
    let ok = with("norkyst.nc");
    run(
        ok.replace(
            "start_lonlat = [4.983092, 60.01583]",
            "start_lonlat = [0.0, -90.0]",
        ),
        &["mission.start_lonlat", "cannot be projected"],
    );
    run(
        ok.replace(
            "start_lonlat = [4.983092, 60.01583]",
            "start_lonlat = [4.983092, 95.0]",
        ),
        &["mission.start_lonlat", "|lat| <= 90"],
    );
    run(
        ok.replace(
            "origin_lonlat = [5.0, 60.0]",
            "origin_lonlat = [5.0, 60.0]\norigin_xy = [0.0, 0.0]",
        ),
        &["domain.origin_xy", "only one of"],
    );
    run(
        ok.replace(
            "center_lonlat = [5.047838, 60.18704]",
            "center_lonlat = [5.04, 60.18]\ncenter = [1.0, 1.0]",
        ),
        &["obstacles[0].center", "exactly one"],
    );
}
