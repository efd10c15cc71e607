//! Criterion benchmark of the level set (`asdplan plan --algo levelset`, MODEL.md §18) on
//! the case: the paper's 100 x 100 domain under a time-varying NetCDF current (the
//! spatially uniform tide of `tests/data/grids/tide-uniform.nc`, whose closed form `T*`
//! meets 22,668.7 s), at the default resolution with its half-resolution estimate, and one
//! resolution alone; and on paper-fixed's vortices and obstacles.

use criterion::{Criterion, criterion_group, criterion_main};

use asdplan::Scenario;
use asdplan::planning::levelset::{self, LevelSetSettings};

fn levelset(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let tide = Scenario::load(&root.join("tests/data/grids/tide-uniform.toml")).unwrap();
    let fixed = Scenario::load(&root.join("scenarios/paper-fixed.toml")).unwrap();
    let mut group = c.benchmark_group("levelset");
    group.sample_size(10);
    let defaults = LevelSetSettings::default();
    group.bench_function("tide_uniform_default_with_estimate", |b| {
        b.iter(|| levelset::solve(&tide, &defaults).unwrap())
    });
    let one = LevelSetSettings {
        estimate_error: false,
        ..LevelSetSettings::default()
    };
    group.bench_function("tide_uniform_0.5_cells", |b| {
        b.iter(|| levelset::solve_at(&tide, &one, 0.5).unwrap())
    });
    group.bench_function("paper_fixed_1_cell", |b| {
        b.iter(|| levelset::solve_at(&fixed, &one, 1.0).unwrap())
    });
    group.finish();
}

criterion_group!(benches, levelset);
criterion_main!(benches);
