//! GA and QPSO over FS, CC and ASD (MODEL.md §7–10).

use crate::testkit;

use std::ops::ControlFlow;

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::opt::{
    Algorithm, Ga, GaParams, IterationRecord, NoObserver, PlanSettings, Qpso, QpsoParams,
    Selection, Solver, plan,
};
use asdplan::{Evaluation, Evaluator, Scenario};
use testkit::{bundled, obstacle, open_scenario, straight_control_points, vortex};

/// A quick scenario: the paper's geometry with a few vortices and a coarse spline.
fn small() -> Scenario {
    let mut s = open_scenario(6);
    s.path.knots = 60;
    s.current.vortices = vec![
        vortex([30.0, 30.0], 15.0, 2.0),
        vortex([50.0, 60.0], -15.0, 2.0),
        vortex([20.0, 60.0], 15.0, 3.0),
    ];
    s
}

const SCHEMES: [Scheme; 4] = [
    Scheme::Fs,
    Scheme::Cc,
    Scheme::Asd { per_annulus: 1 },
    Scheme::Asd { per_annulus: 2 },
];

fn ga() -> Algorithm {
    Algorithm::Ga(GaParams::default())
}

fn qpso() -> Algorithm {
    Algorithm::Qpso(QpsoParams::default())
}

fn solver(alg: Algorithm, enc: &Encoding, rho: usize, seed: u64) -> Box<dyn Solver> {
    let rng = ChaCha8Rng::seed_from_u64(seed);
    match alg {
        Algorithm::Ga(p) => Box::new(Ga::new(enc.clone(), rho, p, rng)),
        Algorithm::Qpso(p) => Box::new(Qpso::new(enc.clone(), rho, p, rng)),
        other => other.build(enc.clone(), rho, rng),
    }
}

/// Steps a solver with real costs and checks every generation's genes.
fn check_generations(s: &Scenario, alg: Algorithm, scheme: Scheme, seed: u64, g: usize) {
    let enc = Encoding::new(s, scheme).unwrap();
    let rho = 24;
    let n = enc.genes();
    let mut sv = solver(alg.clone(), &enc, rho, seed);
    let mut ev = CpuEvaluator::new(s);
    let mut pts = vec![0.0; rho * n];
    let mut evals = vec![Evaluation::UNEVALUATED; rho];
    let l_cells = s.straight_distance_m() / s.domain.cell_size_m;
    for t in 0..=g {
        if t > 0 {
            let costs: Vec<f64> = evals.iter().map(|e| e.cost_s).collect();
            sv.advance(&costs, t, g);
        }
        let genes = sv.genes();
        for (i, x) in genes.iter().enumerate() {
            let d = i % n;
            assert!(
                *x >= enc.lo[d] && *x <= enc.hi[d],
                "{alg:?} {scheme:?} seed {seed} t {t}: gene {d} = {x} outside [{}, {}]",
                enc.lo[d],
                enc.hi[d]
            );
            if scheme == Scheme::Cc && d.is_multiple_of(2) {
                assert_eq!(*x, enc.lo[d], "CC moved an s gene");
            }
        }
        enc.to_points(genes, &mut pts);
        if let Scheme::Asd { per_annulus: q } = scheme {
            let omega = (enc.m / q) as f64;
            for (k, p) in pts.chunks(2).enumerate() {
                let j = k % enc.m + 1;
                let a = j.div_ceil(q) as f64;
                let r = (p[0] - s.start[0]).hypot(p[1] - s.start[1]);
                assert!(
                    r >= (a - 1.0) * l_cells / omega - 1e-9 && r <= a * l_cells / omega + 1e-9,
                    "control point {j} at r = {r} left annulus {a}"
                );
            }
        }
        ev.evaluate(&pts, &mut evals).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]
    #[test]
    fn genes_stay_in_bounds(seed in any::<u64>(), scheme in 0usize..4, qpso in any::<bool>()) {
        let alg = if qpso { self::qpso() } else { ga() };
        check_generations(&small(), alg, SCHEMES[scheme], seed, 15);
    }
}

#[test]
fn genes_stay_in_bounds_for_every_pair() {
    let s = small();
    for alg in Algorithm::builtin() {
        for scheme in SCHEMES {
            for seed in 0..3 {
                check_generations(&s, alg.clone(), scheme, seed, 20);
            }
        }
    }
}

fn settings(alg: Algorithm, scheme: Scheme, seed: u64) -> PlanSettings {
    PlanSettings {
        algorithm: alg,
        scheme,
        population: 30,
        iterations: 25,
        seed,
        ..PlanSettings::default()
    }
}

fn run(s: &Scenario, set: &PlanSettings) -> asdplan::planning::opt::RunResult {
    let mut ev = CpuEvaluator::new(s);
    plan(s, set, &mut ev, &mut NoObserver).unwrap()
}

#[test]
fn best_so_far_never_rises_and_evaluations_add_up() {
    let s = small();
    for alg in Algorithm::builtin() {
        for scheme in SCHEMES {
            let r = run(&s, &settings(alg.clone(), scheme, 7));
            let b = r.best_curve();
            assert_eq!(b.len(), 26);
            assert!(
                b.windows(2).all(|w| w[1] <= w[0]),
                "{alg:?} {scheme:?}: {b:?}"
            );
            assert_eq!(r.evaluations, 30 * 26);
            assert_eq!(r.history.last().unwrap().evaluations, 30 * 26);
            assert!(r.best.feasible());
            // The reported best is what the reference evaluator says of its points.
            let again = CpuEvaluator::new(&s).trace(&r.best_points).evaluation;
            assert_eq!(again, r.best);
        }
    }
}

#[test]
fn ga_elites_survive_into_the_next_generation() {
    let s = small();
    let enc = Encoding::new(&s, Scheme::Asd { per_annulus: 1 }).unwrap();
    let (rho, n) = (40, enc.genes());
    let mut ga = Ga::new(
        enc.clone(),
        rho,
        GaParams::default(),
        ChaCha8Rng::seed_from_u64(1),
    );
    let mut ev = CpuEvaluator::new(&s);
    let mut pts = vec![0.0; rho * n];
    let mut evals = vec![Evaluation::UNEVALUATED; rho];
    for t in 1..10 {
        enc.to_points(ga.genes(), &mut pts);
        ev.evaluate(&pts, &mut evals).unwrap();
        let costs: Vec<f64> = evals.iter().map(|e| e.cost_s).collect();
        let mut order: Vec<usize> = (0..rho).collect();
        order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
        let before = ga.genes().to_vec();
        ga.advance(&costs, t, 10);
        let (n_e, _) = GaParams::default().split(rho);
        for (k, &i) in order[..n_e].iter().enumerate() {
            assert_eq!(&ga.genes()[k * n..(k + 1) * n], &before[i * n..(i + 1) * n]);
        }
    }
}

#[test]
fn same_seed_same_result_bit_for_bit_and_different_seed_differs() {
    let s = small();
    for alg in Algorithm::builtin() {
        let a = run(&s, &settings(alg.clone(), Scheme::Fs, 11));
        let b = run(&s, &settings(alg.clone(), Scheme::Fs, 11));
        assert_eq!(a.best_genes, b.best_genes);
        assert_eq!(a.best.cost_s.to_bits(), b.best.cost_s.to_bits());
        assert_eq!(a.best_curve(), b.best_curve());
        let c = run(&s, &settings(alg.clone(), Scheme::Fs, 12));
        assert_ne!(a.best_genes, c.best_genes);
    }
}

#[test]
fn the_result_does_not_depend_on_the_number_of_threads() {
    // Large enough that the GA's children, the sort and the control-point conversion are
    // split into several rayon tasks.
    let s = small();
    for (alg, selection) in [
        (ga(), Selection::InverseCost),
        (ga(), Selection::Rank),
        (qpso(), Selection::InverseCost),
    ] {
        let mut set = settings(alg.clone(), Scheme::Asd { per_annulus: 1 }, 5);
        set.population = 3000;
        set.iterations = 4;
        if let Algorithm::Ga(p) = &mut set.algorithm {
            p.selection = selection;
        }
        let in_pool = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(&s, &set))
        };
        let (one, four) = (in_pool(1), in_pool(4));
        assert_eq!(one.best_genes, four.best_genes, "{alg:?} {selection:?}");
        assert_eq!(one.best_curve(), four.best_curve(), "{alg:?} {selection:?}");
        let mean = |r: &asdplan::planning::opt::RunResult| {
            r.history
                .iter()
                .map(|h| h.mean_feasible_cost_s.map(f64::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(mean(&one), mean(&four), "{alg:?} {selection:?}");
    }
}

#[test]
fn the_stopping_rule_stops_the_run_and_sets_the_convergence_generation() {
    let s = small();
    let mut set = settings(ga(), Scheme::Asd { per_annulus: 1 }, 3);
    set.iterations = 200;
    let free = run(&s, &set);
    assert_eq!(
        free.history.len(),
        201,
        "off by default: all iterations run"
    );
    set.stop = true;
    let stopped = run(&s, &set);
    assert!(stopped.stopped_early);
    let t = stopped.convergence_generation;
    assert_eq!(stopped.history.len(), t + 1);
    assert!(set.stop_rule.fires(&stopped.best_curve()));
    assert!(!set.stop_rule.fires(&stopped.best_curve()[..t]));
    // The same run without stopping records the same generation.
    assert_eq!(free.convergence_generation, t);
    assert_eq!(&free.best_curve()[..=t], &stopped.best_curve()[..]);
}

#[test]
fn an_observer_sees_every_iteration_and_can_stop_the_run() {
    let s = small();
    let set = settings(qpso(), Scheme::Cc, 5);
    let mut seen = Vec::new();
    let mut obs = |r: &IterationRecord| {
        seen.push(r.iteration);
        if r.iteration == 4 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let mut ev = CpuEvaluator::new(&s);
    let r = plan(&s, &set, &mut ev, &mut obs).unwrap();
    assert_eq!(seen, vec![0, 1, 2, 3, 4]);
    assert_eq!(r.history.len(), 5);
    assert!(r.stopped_early);
}

#[test]
fn plan_goes_around_an_obstacle_on_the_straight_line() {
    let mut s = small();
    s.obstacles = vec![obstacle([30.5, 40.5], 3.0, 0.0, [0.0, 0.0])];
    let straight = CpuEvaluator::new(&s)
        .trace(&straight_control_points(&s))
        .evaluation;
    assert!(!straight.feasible());
    for alg in Algorithm::builtin() {
        let r = run(
            &s,
            &settings(alg.clone(), Scheme::Asd { per_annulus: 1 }, 1),
        );
        assert!(r.best.feasible(), "{alg:?}: {:?}", r.best);
    }
}

#[test]
fn asd_rejects_a_per_annulus_that_does_not_divide_m() {
    let s = small();
    let set = settings(ga(), Scheme::Asd { per_annulus: 4 }, 0);
    let mut ev = CpuEvaluator::new(&s);
    let e = plan(&s, &set, &mut ev, &mut NoObserver).unwrap_err();
    assert!(e.to_string().contains("divide"), "{e}");
}

#[test]
fn plans_on_the_bundled_fixed_obstacle_scenario() {
    let s = bundled("paper-fixed");
    let mut set = settings(ga(), Scheme::Asd { per_annulus: 1 }, 0);
    set.population = 100;
    set.iterations = 60;
    let r = run(&s, &set);
    assert!(r.best.feasible());
    // Within 25 % of the straight-line time at 5 m/s through a ~1.5 m/s field.
    let t0 = s.straight_distance_m() / s.speed_mps;
    assert!(r.best.cost_s < 1.25 * t0, "{} vs {t0}", r.best.cost_s);
}

#[test]
fn runs_in_lockstep_match_runs_alone_bit_for_bit() {
    let s = small();
    let mut sets: Vec<PlanSettings> = (0..4)
        .map(|seed| settings(qpso(), Scheme::Asd { per_annulus: 1 }, seed))
        .collect();
    sets[1].algorithm = ga();
    sets[2].population = 17;
    sets[3].stop = true;
    sets[3].iterations = 150;
    // The observer gets each run's own records, tagged with its index, in iteration order.
    let mut seen: [Vec<IterationRecord>; 4] = Default::default();
    let mut ev = CpuEvaluator::new(&s);
    let together = asdplan::planning::opt::plan_lockstep(&s, &sets, &mut ev, &mut |i, r| {
        seen[i].push(*r);
        ControlFlow::Continue(())
    })
    .unwrap();
    for (k, set) in sets.iter().enumerate() {
        let alone = run(&s, set);
        assert_eq!(together[k].best_genes, alone.best_genes, "run {k}");
        assert_eq!(together[k].best_curve(), alone.best_curve(), "run {k}");
        assert_eq!(
            together[k].convergence_generation,
            alone.convergence_generation
        );
        // Wall times aside, the records are the run's alone.
        let strip = |h: &[IterationRecord]| -> Vec<(usize, f64, usize, u64)> {
            h.iter()
                .map(|r| (r.iteration, r.best_cost_s, r.feasible, r.evaluations))
                .collect()
        };
        assert_eq!(strip(&seen[k]), strip(&alone.history), "run {k}");
    }
    assert!(together[3].stopped_early);
}

/// The CPU evaluator that fails like a lost device from its `fail_at`-th call on.
struct Flaky {
    inner: CpuEvaluator,
    calls: usize,
    fail_at: usize,
}

impl Evaluator for Flaky {
    fn describe(&self) -> String {
        "flaky".into()
    }
    fn backend(&self) -> &'static str {
        "gpu"
    }
    fn control_points(&self) -> usize {
        self.inner.control_points()
    }
    fn set_scenario(&mut self, s: &Scenario) -> Result<(), asdplan::EvalError> {
        self.inner.set_scenario(s)
    }
    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), asdplan::EvalError> {
        self.calls += 1;
        if self.calls >= self.fail_at {
            return Err(asdplan::EvalError::Backend {
                backend: "gpu",
                message: "device lost (simulated)".into(),
            });
        }
        self.inner.evaluate(cps, out)
    }
}

#[test]
fn a_gpu_failing_mid_run_falls_back_to_the_cpu_without_losing_the_run() {
    use asdplan::evaluation::backend::Fallback;
    use asdplan::evaluation::context::Context;
    let mut s = open_scenario(4);
    s.path.knots = 50;
    let set = PlanSettings {
        algorithm: Algorithm::Qpso(QpsoParams::default()),
        population: 20,
        iterations: 10,
        ..PlanSettings::default()
    };
    let flaky = Flaky {
        inner: CpuEvaluator::new(&s),
        calls: 0,
        fail_at: 4,
    };
    let mut fb = Fallback::new(Box::new(flaky), Context::new(&s));
    assert_eq!(fb.backend(), "gpu");
    let r = plan(&s, &set, &mut fb, &mut NoObserver).unwrap();
    assert_eq!(fb.backend(), "cpu");
    let warned = fb.take_warnings();
    assert_eq!(warned.len(), 1, "{warned:?}");
    assert!(warned[0].contains("device lost (simulated)"), "{warned:?}");
    assert!(fb.take_warnings().is_empty());
    let cpu_only = plan(&s, &set, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
    assert_eq!(r.best_genes, cpu_only.best_genes);
    assert_eq!(r.history.len(), 11);

    // A new scenario reaches the CPU that took over; another `m` is refused.
    let cps = straight_control_points(&s);
    let mut moved = s.clone();
    moved.start = [10.0, 10.0];
    fb.set_scenario(&moved).unwrap();
    let mut out = [Evaluation::UNEVALUATED];
    fb.evaluate(&cps, &mut out).unwrap();
    assert_eq!(out[0], CpuEvaluator::new(&moved).trace(&cps).evaluation);
    assert_ne!(out[0], CpuEvaluator::new(&s).trace(&cps).evaluation);
    let mut other = s.clone();
    other.path.control_points = 5;
    assert!(matches!(
        fb.set_scenario(&other),
        Err(asdplan::EvalError::ControlPoints {
            evaluator: 4,
            scenario: 5
        })
    ));
}
