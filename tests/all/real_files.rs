//! Real model output as the models wrote it (`scripts/fetch-corpus.sh`: the NetCDF files of
//! OpenDrift's source distribution, pinned): every file reads or is refused as MODEL.md
//! §15-§17 say, the current of every readable one equals an independent reading (xarray, by
//! the model's own conventions: `scripts/corpus_reference.py`) at 1e-6 m/s, and a default
//! plan on each is feasible. Skipped loudly when the corpus was never fetched.

use std::path::Path;
use std::process::Command;

use crate::asdplan;
use crate::corpus::{Expect, FILES, folder, readable, scenario};

#[test]
fn every_corpus_file_reads_or_is_refused_as_the_model_says() {
    let Some(dir) = folder("real_files::every_corpus_file_reads_or_is_refused_as_the_model_says")
    else {
        return;
    };
    // Every NetCDF file of the package is listed: one added upstream is noticed.
    let mut found = Vec::new();
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "nc") {
                found.push(p.strip_prefix(&dir).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    found.sort();
    let mut listed: Vec<String> = FILES.iter().map(|e| e.path.to_owned()).collect();
    listed.sort();
    assert_eq!(
        found, listed,
        "the corpus and tests/common/corpus.rs's list differ"
    );
    for e in FILES {
        let file = dir.join(e.path);
        let o = asdplan(&["grid-info", file.to_str().unwrap()]);
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert!(!err.contains("panicked"), "{}: {err}", e.path);
        match e.expect {
            Expect::Reads(words) => {
                assert!(o.status.success(), "{}: {err}", e.path);
                for w in words {
                    assert!(out.contains(w), "{}: `{w}` not in\n{out}", e.path);
                }
            }
            Expect::Refused(words) => {
                assert_eq!(o.status.code(), Some(2), "{}: {out}{err}", e.path);
                assert!(
                    err.contains(file.to_str().unwrap()),
                    "the file is not named: {err}"
                );
                for w in words {
                    assert!(err.contains(w), "{}: `{w}` not in {err}", e.path);
                }
            }
        }
    }
}

/// `asdplan current` at the reference's points, against the reference's values.
fn compare_currents(scenario: &Path, dir: &Path) -> (usize, usize) {
    let reference = dir.join("reference.json");
    let o = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/corpus_reference.py"))
        .arg(scenario)
        .arg(&reference)
        .arg("300")
        .output()
        .expect("python3 runs (.ci/run installs xarray, scipy and netCDF4)");
    assert!(
        o.status.success(),
        "{}: corpus_reference.py: {}",
        scenario.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&reference).unwrap()).unwrap();
    let points = dir.join("points.json");
    std::fs::write(
        &points,
        serde_json::json!({"points": r["points"]}).to_string(),
    )
    .unwrap();
    let o = asdplan(&[
        "current",
        scenario.to_str().unwrap(),
        points.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (want, got) = (
        r["expected"].as_array().unwrap(),
        got["samples"].as_array().unwrap(),
    );
    assert_eq!(want.len(), got.len());
    let mut water = 0;
    for (i, (w, g)) in want.iter().zip(got).enumerate() {
        let p = &r["points"][i];
        if w.is_null() {
            assert_eq!(
                g["reason"],
                "land",
                "{}: point {p}: {g}",
                scenario.display()
            );
            continue;
        }
        water += 1;
        for (k, key) in [(0, "u_mps"), (1, "v_mps")] {
            let (a, b) = (g[key].as_f64(), w[k].as_f64().unwrap());
            assert!(
                a.is_some_and(|a| (a - b).abs() <= 1e-6),
                "{}: point {p}: {key} {g} against xarray's {b}",
                scenario.display()
            );
        }
    }
    (water, want.len())
}

#[test]
fn the_current_of_every_corpus_file_is_xarrays_reading_by_the_models_conventions() {
    let Some(dir) = folder("real_files::the_current_of_every_corpus_file_is_xarrays_reading")
    else {
        return;
    };
    for file in readable(&dir) {
        let tmp = tempfile::tempdir().unwrap();
        let s = scenario(&file, tmp.path());
        let (water, all) = compare_currents(&s, tmp.path());
        // Most points are at sea (the skeleton's domain is the grid's), some on land.
        assert!(
            water > all / 2 && water < all,
            "{}: {water} of {all} points at sea",
            file.display()
        );
    }
}

#[test]
fn a_default_plan_on_every_corpus_file_is_feasible_and_says_what_the_forecast_held() {
    let Some(dir) = folder("real_files::a_default_plan_on_every_corpus_file_is_feasible") else {
        return;
    };
    for file in readable(&dir) {
        let tmp = tempfile::tempdir().unwrap();
        let s = scenario(&file, tmp.path());
        let out = tmp.path().join("plan");
        let o = asdplan(&[
            "plan",
            s.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{}: {err}", file.display());
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap())
                .unwrap();
        assert_eq!(r["feasible"], true, "{}", file.display());
        let t = r["travel_time_s"].as_f64().unwrap();
        // The CROCO file's two frames span 3 days, its plan about 5: the rest is held.
        let held = r["forecast_coverage"]["held_after_s"]
            .as_f64()
            .unwrap_or(0.0);
        let name = file.file_name().unwrap().to_string_lossy();
        if name == "croco_his.nc" {
            assert!((held - (t - 259_200.0)).abs() < 1e-6 && held > 0.0, "{r}");
            assert!(
                err.contains("past the forecast's last frame (259200 s on the file's time axis)"),
                "{err}"
            );
        } else if held == 0.0 {
            assert!(
                !err.contains("past the forecast's last frame"),
                "{name}: {err}"
            );
        }
    }
}

#[test]
fn grid_info_gives_the_lon_lat_extent_pyproj_gives_and_points_at_sea() {
    let Some(dir) = folder("real_files::grid_info_gives_the_lon_lat_extent") else {
        return;
    };
    let file =
        dir.join("tests/test_data/16Nov2015_NorKyst_z_surface/norkyst800_subset_16Nov2015.nc");
    let o = asdplan(&["grid-info", file.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    // pyproj's inverse of the grid's boundary, from the file's own CF mapping.
    let script = format!(
        "import netCDF4, numpy as np\nfrom pyproj import CRS, Transformer\n\
         d = netCDF4.Dataset({:?})\nm = d['projection_stere']\n\
         crs = CRS.from_cf({{k: m.getncattr(k) for k in m.ncattrs()}})\n\
         t = Transformer.from_crs(crs, 'EPSG:4326', always_xy=True)\nX, Y = d['X'][:], d['Y'][:]\n\
         xs = np.concatenate([X, X, np.full(len(Y), X[0]), np.full(len(Y), X[-1])])\n\
         ys = np.concatenate([np.full(len(X), Y[0]), np.full(len(X), Y[-1]), Y, Y])\n\
         lo, la = t.transform(xs, ys)\n\
         print(f'lon/lat extent: lon {{lo.min():.4f}} .. {{lo.max():.4f}}, lat {{la.min():.4f}} .. {{la.max():.4f}}')\n",
        file.display().to_string()
    );
    let py = Command::new("python3")
        .arg("-c")
        .arg(&script)
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let want = String::from_utf8_lossy(&py.stdout).trim().to_owned();
    assert!(out.contains(&want), "`{want}` not in\n{out}");
    // Every point it names at sea is one a scenario may start from.
    let line = out.lines().find(|l| l.starts_with("at sea")).unwrap();
    let points: Vec<[f64; 2]> = line
        .split('[')
        .skip(1)
        .map(|p| {
            let v: Vec<f64> = p
                .trim_end_matches([']', ',', ' '])
                .split(", ")
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1]]
        })
        .collect();
    assert_eq!(points.len(), 3, "{line}");
    let tmp = tempfile::tempdir().unwrap();
    let s = scenario(&file, tmp.path());
    let text = std::fs::read_to_string(&s).unwrap();
    for p in points {
        let t = text
            .lines()
            .map(|l| {
                if l.starts_with("start = ") {
                    format!("start_lonlat = [{}, {}]", p[0], p[1])
                } else {
                    l.to_owned()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        asdplan::Scenario::from_toml(&t, &s).unwrap_or_else(|e| panic!("{p:?}: {e}"));
    }
}
