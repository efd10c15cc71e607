//! Criterion benchmark of the optimizers' own work between two evaluations (building the
//! next population and turning genes into control points), at the large populations where
//! it rivals a GPU generation (docs/PERFORMANCE.md, "The planner's own loop").

#[path = "../tests/common/testkit.rs"]
mod testkit;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::opt::{Ga, GaParams, Qpso, QpsoParams, Solver};
use testkit::bundled;

const POPULATION: usize = 100_000;

/// A solver with its initial population, ready for one `advance`.
type MakeSolver = fn(&Encoding) -> Box<dyn Solver>;

fn optimizer(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    let enc = Encoding::new(&scenario, Scheme::Asd { per_annulus: 1 }).unwrap();
    // Costs as a generation might give them: a spread of times, a tenth infeasible.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let costs: Vec<f64> = (0..POPULATION)
        .map(|_| {
            if rng.random::<f64>() < 0.1 {
                f64::INFINITY
            } else {
                19_700.0 + 5_000.0 * rng.random::<f64>()
            }
        })
        .collect();
    let mut points = vec![0.0; POPULATION * enc.genes()];
    let mut group = c.benchmark_group(format!("advance_{POPULATION}"));
    group.sample_size(10);
    let solvers: [(&str, MakeSolver); 2] = [
        ("ga", |e| {
            let rng = ChaCha8Rng::seed_from_u64(0);
            Box::new(Ga::new(e.clone(), POPULATION, GaParams::default(), rng))
        }),
        ("qpso", |e| {
            let rng = ChaCha8Rng::seed_from_u64(0);
            Box::new(Qpso::new(e.clone(), POPULATION, QpsoParams::default(), rng))
        }),
    ];
    for (name, make) in solvers {
        group.bench_function(name, |b| {
            b.iter_batched_ref(
                || make(&enc),
                |s| s.advance(&costs, 1, 100),
                BatchSize::LargeInput,
            )
        });
    }
    group.bench_function("genes_to_points", |b| {
        let genes = make_genes(&enc);
        b.iter(|| enc.to_points(&genes, &mut points))
    });
    group.finish();
}

fn make_genes(enc: &Encoding) -> Vec<f64> {
    let mut genes = vec![0.0; POPULATION * enc.genes()];
    enc.random_genes(&mut ChaCha8Rng::seed_from_u64(2), &mut genes);
    genes
}

criterion_group!(benches, optimizer);
criterion_main!(benches);
