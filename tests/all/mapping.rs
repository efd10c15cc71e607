//! CF grid mappings (MODEL.md §17) against pyproj: `scripts/proj_reference.py` builds each
//! projection with pyproj's own `CRS.from_cf`, so both the CF-to-PROJ table and the
//! projection formulas are checked, within 1e-3 m and 1e-8 degrees.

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
