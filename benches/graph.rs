//! Criterion benchmark of the graph baseline (`asdplan plan --algo graph`) on the paper's
//! scenario: the whole baseline at the defaults (three lattice routes), with one route, and
//! the lattice search alone (16 and 32 neighbours), so a change to any part shows up.

#[path = "../tests/common/testkit.rs"]
mod testkit;

use criterion::{Criterion, criterion_group, criterion_main};

use asdplan::planning::graph::{GraphSettings, Neighbourhood, baseline};
use testkit::bundled;

fn graph(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    let mut group = c.benchmark_group("graph_baseline_paper_open");
    group.sample_size(10);
    group.bench_function("defaults", |b| {
        b.iter(|| baseline(&scenario, &GraphSettings::default()).unwrap())
    });
    let single = GraphSettings {
        routes: false,
        ..Default::default()
    };
    group.bench_function("single_route", |b| {
        b.iter(|| baseline(&scenario, &single).unwrap())
    });
    for nb in [Neighbourhood::N16, Neighbourhood::N32] {
        // One route, one refinement level of one iteration: the time is the lattice's.
        let s = GraphSettings {
            neighbourhood: nb,
            legs: Some(16),
            iterations: 1,
            routes: false,
            ..Default::default()
        };
        group.bench_function(format!("lattice_{}", nb.count()), |b| {
            b.iter(|| baseline(&scenario, &s).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, graph);
criterion_main!(benches);
