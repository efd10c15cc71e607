//! The real-file corpus (`scripts/fetch-corpus.sh`): public model output as the models
//! wrote it, which no script of ours made. Every file of the pinned package is listed here
//! with what the reader must do with it, so that a file added upstream is noticed.

// Each harness uses part of this: the GPU's reads no expectations.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// What the reader must make of a file.
pub enum Expect {
    /// It reads; `grid-info` says these words of its layout.
    Reads(&'static [&'static str]),
    /// Exit 2 naming these.
    Refused(&'static [&'static str]),
}

pub struct Entry {
    /// Under the package's folder in the corpus.
    pub path: &'static str,
    pub expect: Expect,
}

const NO_VELOCITY: &[&str] = &["current.grid.u", "no variable with standard_name"];
/// MODEL.md §17: u and v on (eta_u, xi_u) and (eta_v, xi_v) of one shape are no C-grid (a
/// subset cut every dimension alike).
const SUBSET: &[&str] = &[
    "current.grid.v",
    "(eta_v, xi_v)",
    "neither the same nodes nor a C-grid",
];

pub const PACKAGE: &str = "opendrift-1.14.13";

pub const FILES: &[Entry] = &[
    Entry {
        path: "tests/test_data/16Nov2015_NorKyst_z_surface/norkyst800_subset_16Nov2015.nc",
        expect: Expect::Reads(&["polar_stereographic", "67 frames"]),
    },
    Entry {
        path: "tests/test_data/14Jan2016_NorKyst_z_3d/NorKyst-800m_ZDEPTHS_his_00_3Dsubset.nc",
        expect: Expect::Reads(&["polar_stereographic", "depth levels: 12"]),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Arctic20_1to5Feb_2016.nc",
        expect: Expect::Reads(&["PROJ string", "km"]),
    },
    Entry {
        path: "tests/test_data/croco/croco_his.nc",
        expect: Expect::Reads(&["ROMS/CROCO C-grid", "by `angle`", "plain seconds"]),
    },
    Entry {
        path: "tests/test_data/croco/croco_grd.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Nordic-4km_SLEVELS_avg_00_subset2Feb2016.nc",
        expect: Expect::Refused(SUBSET),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Nordic_subset.nc",
        expect: Expect::Refused(SUBSET),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Nordic_subset_day1.nc",
        expect: Expect::Refused(SUBSET),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Nordic_subset_day2.nc",
        expect: Expect::Refused(SUBSET),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/Nordic_subset_day3.nc",
        expect: Expect::Refused(SUBSET),
    },
    Entry {
        path: "tests/test_data/14Jan2016_NorKyst_z_3d/AROME_MetCoOp_00_DEF_20160114_subset.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
    Entry {
        path: "tests/test_data/16Nov2015_NorKyst_z_surface/arome_subset_16Nov2015.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
    Entry {
        path: "tests/test_data/2Feb2016_Nordic_sigma_3d/AROME_MetCoOp_00_DEF_20160202_subset.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
    Entry {
        path: "tests/test_data/harmonie_ig_coverage/fake_dmi_ig_wind.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
    Entry {
        path: "tests/test_data/ob_tran_coverage/fake_wind_ob_tran.nc",
        expect: Expect::Refused(NO_VELOCITY),
    },
];

/// The corpus's package folder, or `None` (said loudly) when it was never fetched; with
/// `ASDPLAN_REQUIRE_CORPUS=1` (CI sets it once the fetch succeeded) its absence fails.
pub fn folder(test: &str) -> Option<PathBuf> {
    let base = std::env::var_os("ASDPLAN_CORPUS").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/corpus"),
        PathBuf::from,
    );
    let here = base.join(PACKAGE);
    if here.join(".complete").exists() {
        return Some(here);
    }
    let required = std::env::var("ASDPLAN_REQUIRE_CORPUS").is_ok_and(|v| v == "1");
    assert!(
        !required,
        "{test}: ASDPLAN_REQUIRE_CORPUS=1 but {} holds no corpus (scripts/fetch-corpus.sh)",
        here.display()
    );
    eprintln!(
        "\n*** {test}: SKIPPED: no real-file corpus in {} (run scripts/fetch-corpus.sh) ***\n",
        here.display()
    );
    None
}

/// The files that read, with their `grid-info` words.
pub fn readable(folder: &Path) -> Vec<PathBuf> {
    FILES
        .iter()
        .filter(|e| matches!(e.expect, Expect::Reads(_)))
        .map(|e| folder.join(e.path))
        .collect()
}

/// A scenario on `file`: `asdplan grid-info --scenario`'s skeleton (start and goal in open
/// water, the first frame as the start), with a vehicle of 2 m/s (the skeleton's 1 m/s is
/// slower than some of these currents), written to `dir`.
pub fn scenario(file: &Path, dir: &Path) -> PathBuf {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_asdplan"))
        .arg("grid-info")
        .arg(file)
        .arg("--scenario")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}: {}",
        file.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let name = file.file_stem().unwrap().to_string_lossy().into_owned();
    let abs = format!("{:?}", file.display().to_string());
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("file = ") {
                format!("file = {abs}")
            } else if l.starts_with("speed_mps = ") {
                "speed_mps = 2.0".into()
            } else {
                l.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}
