//! Criterion benchmark of the population evaluators: the same work as `asdplan bench`, on
//! the paper's vortex field and on the double-gyre NetCDF forecast (a time-varying grid,
//! whose segments are walked in order), and the paper's field in 2-D beside its 3-D twin
//! (MODEL.md §19: depth genes, decay, the pitch test) in one group, so their ratio is read
//! from one run. The GPU groups run only when an adapter exists (lavapipe counts);
//! `cpu_over_gpu` times both on one population and flags a software adapter that falls
//! behind the CPU by more than issue #36's 15x. `stages` times each stage of one path and
//! `vortex_sum` the tiles of local expansions against the direct sum (issue #41);
//! `ensemble` five members of a forecast against one (issue #42).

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

/// The vortex sum alone (issue #41): the tiles of local expansions against every vortex
/// summed directly, at 1153 points along a curve across paper-open's 50 vortices (one path's
/// segment midpoints), in one group so that the ratio is read from one run.
fn vortex_sum(c: &mut Criterion) {
    use asdplan::model::field::{CurrentField, VortexField};
    let scenario = bundled("paper-open");
    let n = scenario.path.segments();
    let (a, b) = (scenario.start, scenario.goal);
    let (xs, ys): (Vec<f64>, Vec<f64>) = (0..n)
        .map(|i| {
            let s = (i as f64 + 0.5) / n as f64;
            let bend = 15.0 * (std::f64::consts::PI * s).sin();
            (
                a[0] + s * (b[0] - a[0]) + bend,
                a[1] + s * (b[1] - a[1]) - bend,
            )
        })
        .unzip();
    let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
    let mut group = c.benchmark_group("vortex_sum_paper_open_one_path");
    group.sample_size(20);
    group.throughput(Throughput::Elements(n as u64));
    for (name, f) in [
        ("tiles", VortexField::new(&scenario.current)),
        ("direct", VortexField::direct(&scenario.current)),
    ] {
        group.bench_function(name, |bch| {
            bch.iter(|| f.velocities(0.0, &xs, &ys, &mut u, &mut v))
        });
    }
    group.finish();
}

/// Each stage of one path's evaluation on paper-fixed (50 vortices, three moving
/// obstacles), in one group so that their shares are read from one run: the spline points,
/// the currents at the midpoints (the vortex sum), the ground-velocity solve, the arrival
/// times, the obstacle test. The path is the first of a seeded random population that the
/// solve finds feasible, so that every stage runs to its end.
fn stages(c: &mut Criterion) {
    use asdplan::evaluation::context::{Context, Scratch};
    use asdplan::evaluation::cpu;
    let scenario = bundled("paper-fixed");
    let ctx = Context::new(&scenario);
    let mut s = Scratch::new(&ctx);
    let m2 = ctx.dims() * ctx.m;
    let cps = random_population(&scenario, 200, 0x5eed);
    let path = cps
        .chunks_exact(m2)
        .find(|p| {
            cpu::sample_path(&ctx, p, &mut s);
            cpu::time_path(&ctx, &mut s).is_some()
        })
        .expect("a feasible path among 200 random ones")
        .to_vec();
    cpu::sample_path(&ctx, &path, &mut s);
    cpu::time_path(&ctx, &mut s);
    let mut group = c.benchmark_group("stages_paper_fixed_one_path");
    group.sample_size(20);
    group.bench_function("spline_points", |b| {
        b.iter(|| cpu::sample_path(&ctx, &path, &mut s))
    });
    group.bench_function("currents", |b| {
        b.iter(|| cpu::segment_currents(&ctx, &mut s, 0.0))
    });
    group.bench_function("solve", |b| b.iter(|| cpu::segment_times(&ctx, &mut s)));
    group.bench_function("arrival_times", |b| b.iter(|| cpu::arrival_times(&mut s)));
    group.bench_function("obstacles", |b| b.iter(|| cpu::collides(&ctx, &s, None)));
    group.bench_function("whole_path", |b| {
        b.iter(|| cpu::evaluate_path(&ctx, &path, &mut s))
    });
    group.finish();
}

/// paper-open made 3-D: 500 m deep, the current decaying over 100 m, depth genes in [0, 500].
fn three_d(s: &asdplan::Scenario) -> asdplan::Scenario {
    let mut s = s.clone();
    s.depth = Some(asdplan::model::scenario::Depth {
        depth_m: 500.0,
        start_m: 0.0,
        goal_m: 0.0,
        max_pitch_deg: asdplan::model::scenario::DEFAULT_MAX_PITCH_DEG,
        decay_m: Some(100.0),
        bounds_m: [0.0, 500.0],
    });
    s
}

/// 2-D and 3-D per segment, side by side: the same field, population and knots.
fn cpu_depth(c: &mut Criterion) {
    let flat = bundled("paper-open");
    let deep = three_d(&flat);
    let mut group = c.benchmark_group("cpu_evaluate_2d_vs_3d");
    group.sample_size(10);
    let pop = 2000;
    for (name, s) in [("2d", &flat), ("3d", &deep)] {
        let cps = random_population(s, pop, 0x5eed);
        let mut out = vec![Evaluation::UNEVALUATED; pop];
        let mut ev = CpuEvaluator::new(s);
        group.throughput(Throughput::Elements((pop * s.path.segments()) as u64));
        group.bench_with_input(BenchmarkId::new(name, pop), &cps, |b, cps| {
            b.iter(|| ev.evaluate(cps, &mut out).unwrap())
        });
    }
    group.finish();
}

fn gpu(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    match GpuEvaluator::new(&scenario, AdapterChoice::Any) {
        Ok(mut g) => {
            eprintln!("gpu adapter: {}", g.adapter_label());
            let pops: &[usize] = if !g.hardware_gpu() {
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

/// What issue #36 holds the software adapter to: at most this many times slower than the
/// CPU evaluator on the same cores (population 2,000, the paper's 50-vortex field).
const MAX_CPU_OVER_LAVAPIPE: f64 = 15.0;

/// The CPU and the GPU evaluator on the same population, alternated in one group, so that
/// their ratio is read from one run on a shared machine; on a software adapter a ratio
/// above [`MAX_CPU_OVER_LAVAPIPE`] is printed as a regression for review (a timing is never
/// a test's pass or fail).
fn cpu_over_gpu(c: &mut Criterion) {
    let scenario = bundled("paper-open");
    let Ok(mut g) = GpuEvaluator::new(&scenario, AdapterChoice::Any) else {
        eprintln!("skipping cpu_over_gpu: no GPU adapter");
        return;
    };
    let cps = random_population(&scenario, 2000, 0x5eed);
    let mut cpu = CpuEvaluator::new(&scenario);
    let t = alternated(
        c,
        "cpu_over_gpu_paper_open_2000",
        &cps,
        [("cpu", &mut cpu as &mut dyn Evaluator), ("gpu", &mut g)],
    );
    let ratio = t[1] / t[0];
    eprintln!(
        "cpu_over_gpu: the GPU ({}) takes {ratio:.1}x the CPU's time",
        g.adapter_label()
    );
    if !g.hardware_gpu() && ratio > MAX_CPU_OVER_LAVAPIPE {
        eprintln!(
            "\n*** REGRESSION: the software adapter is {ratio:.1}x slower than the CPU \
             evaluator, above the {MAX_CPU_OVER_LAVAPIPE}x of issue #36 ***\n"
        );
    }
}

/// Each evaluator of `evs` on the population `cps`, alternated in one group named `name`;
/// returns each one's mean seconds per generation over every call criterion made (warm-up
/// included), so that their ratios are read from one run on a shared machine.
fn alternated<const N: usize>(
    c: &mut Criterion,
    name: &str,
    cps: &[f64],
    evs: [(&str, &mut dyn Evaluator); N],
) -> [f64; N] {
    let pop = cps.len() / (2 * evs[0].1.control_points());
    let mut out = vec![Evaluation::UNEVALUATED; pop];
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    let mut total = [(0.0f64, 0u64); N];
    for (k, (name, ev)) in evs.into_iter().enumerate() {
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let start = std::time::Instant::now();
                for _ in 0..iters {
                    ev.evaluate(cps, &mut out).unwrap();
                }
                let t = start.elapsed();
                total[k].0 += t.as_secs_f64();
                total[k].1 += iters;
                t
            })
        });
    }
    group.finish();
    total.map(|(s, n)| s / n.max(1) as f64)
}

/// What issue #42 holds an ensemble to: five members cost at most about five times one.
const MAX_FIVE_MEMBERS_OVER_ONE: f64 = 5.5;

/// The five-member jet ensemble (MODEL.md §20) against its member 0 alone, population
/// 2,000, on the CPU and (every member in one dispatch) the GPU: the ratio per path is
/// printed, and flagged for review above [`MAX_FIVE_MEMBERS_OVER_ONE`].
fn ensemble(c: &mut Criterion) {
    use asdplan::evaluation::backend::{Backend, make_evaluator};
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ensemble/jet.toml");
    let all = asdplan::Scenario::load(&path).expect("the jet ensemble loads");
    let one = asdplan::evaluation::ensemble::member(&all, 0).expect("member 0");
    let cps = random_population(&all, 2000, 0x5eed);
    for backend in [Backend::Cpu, Backend::Gpu] {
        let (Ok(mut five), Ok(mut alone)) =
            (make_evaluator(backend, &all), make_evaluator(backend, &one))
        else {
            eprintln!(
                "skipping the {} ensemble benchmark: no adapter",
                backend.name()
            );
            continue;
        };
        let name = format!("{}_ensemble_jet_2000", backend.name());
        let t = alternated(
            c,
            &name,
            &cps,
            [
                ("five_members", five.as_mut()),
                ("member_0", alone.as_mut()),
            ],
        );
        let ratio = t[0] / t[1];
        eprintln!(
            "{name}: {} costs {ratio:.2}x one member per path",
            five.describe()
        );
        if ratio > MAX_FIVE_MEMBERS_OVER_ONE {
            eprintln!(
                "\n*** REGRESSION: five members cost {ratio:.2}x one, above issue #42's \
                 {MAX_FIVE_MEMBERS_OVER_ONE}x ***\n"
            );
        }
    }
}

criterion_group!(
    benches,
    cpu,
    ensemble,
    stages,
    vortex_sum,
    cpu_depth,
    gpu,
    cpu_over_gpu
);
criterion_main!(benches);
