//! The differential test of the three evaluators (MODEL.md §12): the f64 CPU reference, the
//! shader's f32 port and the shader itself, on random scenarios built over every layout the
//! readers know (each grid fixture's file, and the bundled scenarios) and random paths of
//! every scheme.
//!
//! A scenario is its base file with the mission drawn again: start and goal anywhere in the
//! domain, the start time anywhere from 3 hours before the grid's first frame to late in its
//! span (which frames a walk spans decided the GPU's answers once), the vehicle's speed
//! scaled (so that currents too strong to cross come and go), 0-3 obstacles fixed, growing
//! or moving (in 3-D some between depths), and on a vortex field the vortices themselves;
//! each base's second variant has speed genes (MODEL.md §21) and a power model.
//! Then `PATHS` paths of each of FS, CC, ASD and open are costed by all three.
//!
//! The shader must agree with its port (the same f32 arithmetic) and with the reference
//! within §12: reasons equal and times within 1e-4, except for paths whose margins
//! (`cpu::margins`) put them within §12's distance of a limit; those are counted and capped
//! at 1 % of a scenario's paths. A failure names the base, the seed and the path, so that
//! `DIFFERENTIAL_SEED=<seed>` reproduces it; `DIFFERENTIAL_DUMP=DIR` also writes each
//! variant as `DIR/variant-SEED.toml` and a differing path as `DIR/path-SEED-I.json`, for
//! `asdplan eval` on either backend.

use std::path::{Path, PathBuf};

use asdplan::evaluation::context::Context;
use asdplan::evaluation::cpu::{CpuEvaluator, margins};
use asdplan::evaluation::gpu::{evaluate_wgsl, pack};
use asdplan::model::field::cftime;
use asdplan::model::schemes::Scheme;
use asdplan::{Evaluation, Evaluator, Scenario};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::gpu;
use crate::parity::population;

/// Paths per scheme and scenario.
const PATHS: usize = 256;
/// Random scenarios per base.
const VARIANTS: u64 = 2;
const SCHEMES: [Scheme; 4] = [
    Scheme::Fs,
    Scheme::Cc,
    Scheme::Asd { per_annulus: 1 },
    Scheme::Open,
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every base: each grid fixture (every reader layout: packed lon/lat with land, 0..360,
/// decreasing latitude, projected with and without an origin, polar stereographic, Lambert,
/// curvilinear, C-grids, z-levels and s-levels, files split in time) and the bundled
/// scenarios (vortex fields with fixed, growing and moving obstacles, the double gyre, a
/// moving ship, the 3-D deep route).
fn bases() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(root().join("tests/data/grids"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    for name in [
        "paper-fixed",
        "paper-propagated",
        "paper-moving",
        "ship-forecast",
        "double-gyre",
        "deep-route",
    ] {
        out.push(root().join("scenarios").join(format!("{name}.toml")));
    }
    out.sort();
    out
}

fn point(rng: &mut ChaCha8Rng, s: &Scenario) -> toml::Value {
    let x = rng.random_range(0.02..0.98) * s.domain.width;
    let y = rng.random_range(0.02..0.98) * s.domain.height;
    toml::Value::Array(vec![x.into(), y.into()])
}

fn obstacle(rng: &mut ChaCha8Rng, s: &Scenario, start: &toml::Value) -> Option<toml::Table> {
    let c = point(rng, s);
    let side = s.domain.width.min(s.domain.height);
    let sigma = rng.random_range(0.005..0.04) * side;
    let (cx, cy) = (c[0].as_float()?, c[1].as_float()?);
    let (sx, sy) = (start[0].as_float()?, start[1].as_float()?);
    if (cx - sx).hypot(cy - sy) <= 2.0 * sigma + 0.01 * side {
        return None;
    }
    let mut o = toml::Table::new();
    o.insert("center".into(), c);
    o.insert("sigma".into(), sigma.into());
    match rng.random_range(0..3) {
        0 => {}
        1 => {
            o.insert("growth_mps".into(), rng.random_range(0.0..0.05).into());
        }
        _ => {
            let v = vec![
                rng.random_range(-1.0..1.0).into(),
                rng.random_range(-1.0..1.0).into(),
            ];
            o.insert("velocity_mps".into(), toml::Value::Array(v));
            o.insert("growth_mps".into(), rng.random_range(0.0..0.02).into());
        }
    }
    if let Some(d) = &s.depth
        && rng.random_bool(0.5)
    {
        let top = rng.random_range(0.0..0.6) * d.depth_m;
        let bottom = top + rng.random_range(0.1..0.4) * d.depth_m;
        o.insert(
            "depth_m".into(),
            toml::Value::Array(vec![top.into(), bottom.min(d.depth_m).into()]),
        );
    }
    Some(o)
}

/// A fresh vortex field: 0-60 vortices of either sense.
fn vortices(rng: &mut ChaCha8Rng, s: &Scenario) -> toml::Value {
    let n = rng.random_range(0..=60);
    let list = (0..n)
        .map(|_| {
            let mut v = toml::Table::new();
            v.insert("center".into(), point(rng, s));
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            v.insert(
                "strength".into(),
                (sign * rng.random_range(3.0..20.0)).into(),
            );
            v.insert("radius".into(), rng.random_range(0.5..5.0).into());
            toml::Value::Table(v)
        })
        .collect();
    toml::Value::Array(list)
}

/// The base file with its mission drawn again by `seed`; `None` when the draw is one the
/// validation refuses (a start on land, say), for the caller to draw again.
fn variant(base: &Path, seed: u64) -> Option<Scenario> {
    let text = std::fs::read_to_string(base).unwrap();
    let s = Scenario::load(base).unwrap_or_else(|e| panic!("{e}"));
    let mut t: toml::Table = text.parse().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = point(&mut rng, &s);
    let mission = t.get_mut("mission")?.as_table_mut()?;
    for key in ["start_lonlat", "goal_lonlat"] {
        mission.remove(key);
    }
    mission.insert("start".into(), start.clone());
    mission.insert("goal".into(), point(&mut rng, &s));
    if let Some(g) = &s.current.grid
        && !g.is_steady()
    {
        let span = g.times_s.last().copied().unwrap_or(0.0).max(0.0);
        let offset = rng.random_range(-3.0 * 3600.0..=0.8 * span);
        let at = g.origin.start_epoch + offset;
        let value: toml::Value = if g.origin.dated {
            cftime::format(at).into()
        } else {
            at.into()
        };
        mission.insert("start_time".into(), value);
    }
    let speed = s.speed_mps * rng.random_range(0.6..1.6);
    let vehicle = t.get_mut("vehicle")?.as_table_mut()?;
    vehicle.insert("speed_mps".into(), speed.into());
    if (seed / 10) % 2 == 1 {
        // The second variant of each base takes speed genes (MODEL.md §21), in a range about
        // the speed drawn above. Not much slower: from half the speed, a random population
        // has paths with a segment that crawls at a few mm/s over ground for half the path's
        // time, where f32 cannot give 1e-4 (the time's condition number is V / g), though
        // §12's margins (1e-3 m/s) do not excuse them; the speeds drawn above already
        // reach such crawls as often as a fixed speed does.
        let range = toml::Value::Array(vec![(0.7 * speed).into(), (1.2 * speed).into()]);
        vehicle.insert("speed_range_mps".into(), range);
        let power: toml::Table = toml::from_str("hotel_w = 20.0\npropulsion_w = 100.0").ok()?;
        vehicle.insert("power".into(), toml::Value::Table(power));
    }
    let obstacles: Vec<toml::Value> = (0..rng.random_range(0..=3))
        .filter_map(|_| obstacle(&mut rng, &s, &start).map(toml::Value::Table))
        .collect();
    t.insert("obstacles".into(), toml::Value::Array(obstacles));
    if s.current.grid.is_none() && s.depth.is_none() {
        let current = t
            .entry("current")
            .or_insert(toml::Value::Table(toml::Table::new()));
        current
            .as_table_mut()?
            .insert("vortices".into(), vortices(&mut rng, &s));
    }
    let text = toml::to_string(&t).unwrap();
    let s = Scenario::from_toml(&text, base).ok()?;
    dump(base, seed, &t);
    Some(s)
}

/// With `DIFFERENTIAL_DUMP=DIR`, the variant as a scenario file `DIR/variant-SEED.toml`
/// (its grid files by absolute path), for `asdplan eval` to reproduce a failure with.
fn dump(base: &Path, seed: u64, t: &toml::Table) {
    let Ok(dir) = std::env::var("DIFFERENTIAL_DUMP") else {
        return;
    };
    let mut t = t.clone();
    let grid =
        (t.get_mut("current").and_then(|c| c.get_mut("grid"))).and_then(|g| g.as_table_mut());
    if let Some(g) = grid {
        let abs = |v: &toml::Value| {
            let f = v.as_str().unwrap_or_default();
            toml::Value::String(base.with_file_name(f).display().to_string())
        };
        if let Some(f) = g.get("file").map(abs) {
            g.insert("file".into(), f);
        }
        if let Some(list) = g.get("files").and_then(|f| f.as_array()) {
            let files = list.iter().map(abs).collect();
            g.insert("files".into(), toml::Value::Array(files));
        }
    }
    let path = Path::new(&dir).join(format!("variant-{seed}.toml"));
    std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
}

/// The same reason, and the times and energies (MODEL.md §21) within `rel`.
fn agree(a: &Evaluation, b: &Evaluation, rel: f64) -> bool {
    let close = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => (x - y).abs() <= rel * x.abs().max(1.0),
        (None, None) => true,
        _ => false,
    };
    a.failure == b.failure
        && close(a.travel_time_s, b.travel_time_s)
        && close(a.energy_wh, b.energy_wh)
}

/// What one scenario gave: paths compared and paths excused.
pub struct Tally {
    pub paths: usize,
    pub excused: usize,
}

/// All three evaluators on one scenario's populations; panics naming the path that differs
/// beyond what §12 excuses.
pub fn compare(s: &Scenario, what: &str, seed: u64) -> Tally {
    let dims = s.dims();
    let m = s.path.control_points;
    let per = dims * m;
    let mut cps = Vec::new();
    for (k, scheme) in SCHEMES.into_iter().enumerate() {
        cps.extend(population(s, scheme, PATHS, seed * 8 + k as u64));
    }
    let n = cps.len() / per;
    let mut cpu = vec![Evaluation::UNEVALUATED; n];
    let mut reference = CpuEvaluator::new(s);
    reference.evaluate(&cps, &mut cpu).unwrap();
    let ctx = Context::new(s);
    let packed = pack::pack(&s.current, &ctx);
    let mut g = gpu(s);
    let mut shader = vec![Evaluation::UNEVALUATED; n];
    g.evaluate(&cps, &mut shader).unwrap();
    // The port of the kernel the shader ran.
    let per_path = g.per_path();
    let port: Vec<Evaluation> = cps
        .par_chunks(per)
        .map(|c| evaluate_wgsl::evaluate_cells_with(&packed, &ctx, c, per_path))
        .collect();
    let mut excused = 0;
    for i in 0..n {
        let path = &cps[i * per..(i + 1) * per];
        let scheme = SCHEMES[i / PATHS];
        if agree(&cpu[i], &shader[i], 1e-4) && agree(&port[i], &shader[i], 1e-5) {
            continue;
        }
        let mg = margins(reference.context(), path);
        if let Ok(dir) = std::env::var("DIFFERENTIAL_DUMP") {
            let points: Vec<Vec<f64>> = path.chunks(dims).map(<[f64]>::to_vec).collect();
            let file = Path::new(&dir).join(format!("path-{seed}-{i}.json"));
            let json = serde_json::json!({ "paths": [points] }).to_string();
            std::fs::write(file, json).unwrap();
        }
        assert!(
            mg.near_a_limit(),
            "{what} (DIFFERENTIAL_SEED={seed}), path {i} ({scheme:?}) differs away from every \
             limit: cpu {:?}, port {:?}, shader {:?}; margins {mg:?}; control points {path:?}",
            cpu[i],
            port[i],
            shader[i]
        );
        excused += 1;
    }
    Tally { paths: n, excused }
}

pub fn the_shader_its_port_and_the_reference_agree_on_random_scenarios_of_every_layout() {
    let only: Option<u64> = std::env::var("DIFFERENTIAL_SEED")
        .ok()
        .and_then(|s| s.parse().ok());
    let (mut total, mut excused, mut scenarios) = (0, 0, 0);
    for (b, base) in bases().iter().enumerate() {
        let name = base.file_name().unwrap().to_string_lossy().into_owned();
        for v in 0..VARIANTS {
            let first = 1000 * b as u64 + 10 * v;
            // A few draws until the validation takes one (a start on land is refused).
            let Some((seed, s)) = (first..first + 10)
                .filter(|seed| only.is_none_or(|o| o == *seed))
                .find_map(|seed| variant(base, seed).map(|s| (seed, s)))
            else {
                assert!(only.is_some(), "{name}: no valid variant in 10 draws");
                continue;
            };
            let t = compare(&s, &name, seed);
            assert!(
                t.excused * 100 <= t.paths,
                "{name} (DIFFERENTIAL_SEED={seed}): {} of {} paths excused, above 1 %",
                t.excused,
                t.paths
            );
            total += t.paths;
            excused += t.excused;
            scenarios += 1;
        }
    }
    eprintln!(
        "differential: {scenarios} scenarios, {total} paths, {excused} excused as near a limit"
    );
    assert!(only.is_some() || scenarios >= 2 * bases().len());
}
