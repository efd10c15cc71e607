//! Small scenarios built in code, shared by the unit tests, `tests/` and `benches/` (each
//! includes this file); not part of the library.
#![allow(dead_code)]

use asdplan::model::field::{CurrentSource, Vortex};
use asdplan::model::scenario::{Domain, Obstacle, PathSpec, Scenario};

/// The paper's geometry with no current and no obstacles: 100 x 100 cells of 1 km,
/// 5 m/s, S = (1, 1), D = (60, 80), 1152 knots, cubic, theta in [0, 90] deg.
pub fn open_scenario(m: usize) -> Scenario {
    Scenario {
        name: "test-open".into(),
        description: None,
        domain: Domain {
            width: 100.0,
            height: 100.0,
            cell_size_m: 1000.0,
        },
        speed_mps: 5.0,
        start: [1.0, 1.0],
        goal: [60.0, 80.0],
        path: PathSpec {
            control_points: m,
            knots: 1152,
            degree: 3,
            theta_deg: [0.0, 90.0],
        },
        current: CurrentSource::default(),
        obstacles: Vec::new(),
        depth: None,
        endurance: Default::default(),
        origin_lonlat: None,
        georef: None,
        start_epoch: None,
        source_sha256: None,
        source_file: None,
    }
}

/// `m` control points evenly spaced on the straight line S -> D, so the spline is the
/// straight segment itself.
pub fn straight_control_points(s: &Scenario) -> Vec<f64> {
    let m = s.path.control_points;
    (1..=m)
        .flat_map(|j| {
            let f = j as f64 / (m + 1) as f64;
            [
                s.start[0] + f * (s.goal[0] - s.start[0]),
                s.start[1] + f * (s.goal[1] - s.start[1]),
            ]
        })
        .collect()
}

pub fn vortex(center: [f64; 2], strength: f64, radius: f64) -> Vortex {
    Vortex {
        center,
        strength,
        radius,
    }
}

pub fn obstacle(center: [f64; 2], sigma: f64, growth_mps: f64, velocity_mps: [f64; 2]) -> Obstacle {
    Obstacle {
        center,
        sigma,
        growth_mps,
        velocity_mps,
        depth_m: None,
    }
}

/// The repository root: `ASDPLAN_ROOT` when set (a test binary copied to another machine,
/// as `scripts/device-check.sh` does), else where it was built.
pub fn root() -> std::path::PathBuf {
    std::env::var_os("ASDPLAN_ROOT")
        .map(Into::into)
        .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into())
}

/// Loads one of the bundled scenario files by name (e.g. `paper-open`).
pub fn bundled(name: &str) -> Scenario {
    let path = root().join("scenarios").join(format!("{name}.toml"));
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}
