//! The NetCDF grid fixtures of `tests/data/grids` (made by `scripts/make_grids.py`), shared
//! by the CPU and the GPU tests.
#![allow(dead_code)]

use std::path::PathBuf;

use asdplan::evaluation::wire::PathsFile;
use asdplan::{Evaluation, Evaluator, Scenario};

pub fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/grids")
        .join(name)
}

pub const FIXTURES: [&str; 6] = [
    "cmems",
    "hycom",
    "projected",
    "projected-offset",
    "norkyst",
    "lcc-east",
];

/// Curvilinear grids and C-grids (MODEL.md §17), listed apart: their reference values are
/// the same kind, but a test may ask for one layout or the other.
pub const CURVILINEAR: [&str; 3] = ["curvilinear", "croco", "croco-xy"];

pub fn load(name: &str) -> (Scenario, Vec<f64>, usize) {
    let s = Scenario::load(&data(&format!("{name}.toml"))).unwrap();
    let text = std::fs::read_to_string(data(&format!("{name}.paths.json"))).unwrap();
    let paths: PathsFile = serde_json::from_str(&text).unwrap();
    let n = paths.paths.len();
    let cps: Vec<f64> = paths.paths.iter().flatten().flatten().copied().collect();
    (s, cps, n)
}

pub fn evaluate(ev: &mut dyn Evaluator, cps: &[f64], n: usize) -> Vec<Evaluation> {
    let mut out = vec![Evaluation::UNEVALUATED; n];
    ev.evaluate(cps, &mut out).unwrap();
    out
}
