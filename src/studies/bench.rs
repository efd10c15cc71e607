//! Throughput measurement shared by `asdplan bench` and the criterion benchmark.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::evaluation::{EvalError, Evaluation, Evaluator};
use crate::model::scenario::Scenario;
use crate::model::schemes::{Encoding, Scheme};

/// A reproducible population of ASD paths (one control point per annulus), as a planner's
/// first generation would be: flat Cartesian control points, path after path.
pub fn random_population(scenario: &Scenario, paths: usize, seed: u64) -> Vec<f64> {
    let enc = Encoding::new(scenario, Scheme::Asd { per_annulus: 1 })
        // q = 1 divides every m >= 1 (MODEL.md §7), the only way Encoding::new fails.
        .expect("one control point per annulus always divides m");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut genes = vec![0.0; paths * enc.genes()];
    enc.random_genes(&mut rng, &mut genes);
    let mut points = vec![0.0; genes.len()];
    enc.to_points(&genes, &mut points);
    points
}

#[derive(Debug, Clone, Serialize)]
pub struct BenchResult {
    pub backend: String,
    pub adapter: Option<String>,
    pub population: usize,
    /// The members every path is evaluated in (MODEL.md §20), 1 for one current.
    pub members: usize,
    pub paths_per_s: f64,
    /// Paths times members per second: what one member of an ensemble costs per path.
    pub member_paths_per_s: f64,
    pub segments_per_s: f64,
    pub ms_per_generation: f64,
    /// Of `ms_per_generation`, the host's part (control points in, results out); `None`
    /// on the CPU, where it is all host.
    pub host_ms_per_generation: Option<f64>,
}

/// Evaluates one population `reps` times after a warm-up and reports the median.
pub fn measure(
    scenario: &Scenario,
    evaluator: &mut dyn Evaluator,
    population: usize,
    reps: usize,
) -> Result<BenchResult, EvalError> {
    let cps = random_population(scenario, population, 0x5eed);
    let mut out = vec![Evaluation::UNEVALUATED; population];
    evaluator.evaluate(&cps, &mut out)?;
    // (wall seconds, host seconds) per repetition; the median repetition is reported.
    let mut reps_s = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        evaluator.evaluate(&cps, &mut out)?;
        let wall = t.elapsed().as_secs_f64();
        reps_s.push((wall, evaluator.last_device_s().map(|d| wall - d)));
    }
    reps_s.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (median, host) = reps_s[reps_s.len() / 2];
    let paths_per_s = population as f64 / median;
    Ok(BenchResult {
        backend: evaluator.backend().to_owned(),
        adapter: evaluator.adapter(),
        population,
        members: evaluator.members(),
        paths_per_s,
        member_paths_per_s: paths_per_s * evaluator.members() as f64,
        segments_per_s: paths_per_s * scenario.path.segments() as f64,
        ms_per_generation: median * 1e3,
        host_ms_per_generation: host.map(|h| h * 1e3),
    })
}
