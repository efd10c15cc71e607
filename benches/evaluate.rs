//! Criterion benchmark of the population evaluators: the same work as `asdplan bench`, on
//! the paper's vortex field and on the double-gyre NetCDF forecast (a time-varying grid,
//! whose segments are walked in order). The GPU groups run only when an adapter exists
//! (lavapipe counts).

#[path = "../tests/common/testkit.rs"]
mod testkit;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
use asdplan::studies::bench::random_population;
use asdplan::{CpuEvaluator, Evaluation, Evaluator};
use testkit::bundled;

fn run_group(c: &mut Criterion, name: &str, ev: &mut dyn Evaluator, pops: &[usize]) {
    let scenario = if name.contains("gyre") {
        gyre()
    } else {
        bundled("paper-open")
    };
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    for &pop in pops {
        let cps = random_population(&scenario, pop, 0x5eed);
        let mut out = vec![Evaluation::UNEVALUATED; pop];
        group.throughput(Throughput::Elements(pop as u64));
        group.bench_with_input(BenchmarkId::from_parameter(pop), &cps, |b, cps| {
            b.iter(|| ev.evaluate(cps, &mut out).unwrap())
        });
    }
    group.finish();
}

fn gyre() -> asdplan::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/double-gyre.toml");
    asdplan::Scenario::load(&path).expect("the bundled double-gyre scenario loads")
}

fn cpu(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    run_group(
        c,
        "cpu_evaluate_paper_open",
        &mut CpuEvaluator::new(&scenario),
        &[200, 2000],
    );
    run_group(
        c,
        "cpu_evaluate_double_gyre",
        &mut CpuEvaluator::new(&gyre()),
        &[200, 2000],
    );
}

fn gpu(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    match GpuEvaluator::new(&scenario, AdapterChoice::Any) {
        Ok(mut g) => {
            eprintln!("gpu adapter: {}", g.adapter_label());
            let pops: &[usize] = if g.adapter().device_type == wgpu::DeviceType::Cpu {
                &[200, 2000]
            } else {
                &[2000, 20000, 200000]
            };
            run_group(c, "gpu_evaluate_paper_open", &mut g, pops);
            if let Ok(mut g) = GpuEvaluator::new(&gyre(), AdapterChoice::Any) {
                run_group(c, "gpu_evaluate_double_gyre", &mut g, pops);
            }
        }
        Err(e) => eprintln!("skipping the GPU benchmark: {e}"),
    }
}

criterion_group!(benches, cpu, gpu);
criterion_main!(benches);
