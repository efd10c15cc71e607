//! Criterion benchmark of the population evaluator: the same work as `asdplan bench`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use asdplan::bench::random_population;
use asdplan::testkit::bundled;
use asdplan::{CpuEvaluator, Evaluation, Evaluator};

fn cpu(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    let mut ev = CpuEvaluator::new(&scenario);
    let mut group = c.benchmark_group("cpu_evaluate_paper_open");
    group.sample_size(10);
    for pop in [200usize, 2000] {
        let cps = random_population(&scenario, pop, 0x5eed);
        let mut out = vec![Evaluation::UNEVALUATED; pop];
        group.throughput(Throughput::Elements(pop as u64));
        group.bench_with_input(BenchmarkId::from_parameter(pop), &cps, |b, cps| {
            b.iter(|| ev.evaluate(cps, &mut out).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, cpu);
criterion_main!(benches);
