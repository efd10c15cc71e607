//! The GPU evaluator against the CPU reference (MODEL.md §12): random populations, the
//! analytic edge cases, stage by stage, the shader against its f32 port, dispatch splits,
//! determinism, and runs on the GPU against runs on the CPU.

use crate::{COST_RTOL, gpu, testkit};

use asdplan::evaluation::cpu::{CpuEvaluator, margins};
use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::planning::opt::{Algorithm, NoObserver, PlanSettings, plan};
use asdplan::studies::bench::random_population;
use asdplan::{Evaluation, Evaluator, Scenario};
use rand::SeedableRng;
use testkit::{bundled, obstacle, open_scenario, straight_control_points};

fn eval_all(ev: &mut dyn Evaluator, cps: &[f64], n: usize) -> Vec<Evaluation> {
    let mut out = vec![Evaluation::UNEVALUATED; n];
    ev.evaluate(cps, &mut out).unwrap();
    out
}

/// Compares GPU with CPU path by path (2-D or 3-D; reasons, times and energies); returns how
/// many paths were excused as near a limit (MODEL.md §12, with §19's margins in 3-D).
pub fn assert_parity(s: &Scenario, g: &mut GpuEvaluator, cps: &[f64], what: &str) -> usize {
    let m2 = s.dims() * s.path.control_points;
    let n = cps.len() / m2;
    let cpu = eval_all(&mut CpuEvaluator::new(s), cps, n);
    let gpu = eval_all(g, cps, n);
    let cpu_ctx = CpuEvaluator::new(s);
    let mut excused = 0;
    for i in 0..n {
        let (c, q) = (cpu[i], gpu[i]);
        let agree = c.failure == q.failure
            && match (c.travel_time_s, q.travel_time_s) {
                (Some(a), Some(b)) => (a - b).abs() <= COST_RTOL * a.abs(),
                (None, None) => true,
                _ => false,
            }
            && (c.cost_s == q.cost_s || (c.cost_s - q.cost_s).abs() <= COST_RTOL * c.cost_s)
            && match (c.energy_wh, q.energy_wh) {
                (Some(a), Some(b)) => (a - b).abs() <= COST_RTOL * a.abs(),
                (None, None) => true,
                _ => false,
            };
        if !agree {
            let mg = margins(cpu_ctx.context(), &cps[i * m2..(i + 1) * m2]);
            assert!(
                mg.near_a_limit(),
                "{what}: path {i} differs and is not near a limit: cpu {c:?} gpu {q:?} {mg:?}"
            );
            excused += 1;
        }
    }
    excused
}

pub fn population(s: &Scenario, scheme: Scheme, n: usize, seed: u64) -> Vec<f64> {
    let enc = Encoding::new(s, scheme).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut genes = vec![0.0; n * enc.genes()];
    enc.random_genes(&mut rng, &mut genes);
    let mut pts = vec![0.0; genes.len()];
    enc.to_points(&genes, &mut pts);
    pts
}

pub fn parity_on_random_populations_of_every_scheme_and_bundled_scenario() {
    for name in [
        "paper-open",
        "paper-fixed",
        "paper-propagated",
        "paper-moving",
    ] {
        let s = bundled(name);
        let mut g = gpu(&s);
        for (k, scheme) in [Scheme::Fs, Scheme::Cc, Scheme::Asd { per_annulus: 1 }]
            .into_iter()
            .enumerate()
        {
            let cps = population(&s, scheme, 96, 17 + k as u64);
            let excused = assert_parity(&s, &mut g, &cps, &format!("{name} {scheme:?}"));
            assert!(excused <= 2, "{name} {scheme:?}: {excused} paths excused");
        }
    }
}

pub fn parity_on_the_analytic_edge_cases() {
    let base = open_scenario(12);
    let d = {
        let (dx, dy) = (base.goal[0] - base.start[0], base.goal[1] - base.start[1]);
        let n = dx.hypot(dy);
        [dx / n, dy / n]
    };
    let tm = 0.5 * base.straight_distance_m() / base.speed_mps;
    let mut cases: Vec<(&str, Scenario, Vec<f64>)> = Vec::new();
    let straight = straight_control_points(&base);
    cases.push(("zero current", base.clone(), straight.clone()));
    for (label, bg) in [
        ("along", [1.5 * d[0], 1.5 * d[1]]),
        ("against", [-1.5 * d[0], -1.5 * d[1]]),
        ("across", [3.0 * d[1], -3.0 * d[0]]),
        ("too strong", [5.5 * d[1], -5.5 * d[0]]),
    ] {
        let mut s = base.clone();
        s.current.background_mps = bg;
        cases.push((label, s, straight.clone()));
    }
    let mut s = base.clone();
    s.obstacles = vec![obstacle([30.5, 40.5], 0.5, 0.0, [0.0, 0.0])];
    cases.push(("obstacle on the line", s, straight.clone()));
    let mut s = base.clone();
    s.obstacles = vec![obstacle([30.5 - 0.002 * tm, 40.5], 0.5, 0.0, [2.0, 0.0])];
    cases.push(("moving, timed to meet", s, straight.clone()));
    let mut s = base.clone();
    s.obstacles = vec![obstacle(
        [30.5 - 0.002 * (tm + 3000.0), 40.5],
        0.5,
        0.0,
        [2.0, 0.0],
    )];
    cases.push(("moving, passes after", s, straight.clone()));
    let mut s = base.clone();
    s.obstacles = vec![obstacle(
        [30.5 + 1.5 * d[1], 40.5 - 1.5 * d[0]],
        0.5,
        0.1,
        [0.0, 0.0],
    )];
    cases.push(("growth", s, straight.clone()));
    let mut s = open_scenario(2);
    s.obstacles = vec![obstacle([60.0, 78.0], 0.5, 0.0, [0.0, 0.0])];
    cases.push((
        "out of domain and colliding",
        s,
        vec![-20.0, 30.0, 30.0, 60.0],
    ));
    let mut s = open_scenario(2);
    s.current.background_mps = [30.0, -30.0];
    cases.push((
        "too strong and out of domain",
        s,
        vec![-20.0, 30.0, 30.0, 60.0],
    ));
    let mut s = open_scenario(3);
    s.path.degree = 1;
    s.path.knots = 7;
    cases.push((
        "zero-length segments",
        s,
        vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    ));
    let mut s = open_scenario(2);
    s.start = [0.0, 0.0];
    s.goal = [50.0, 0.0];
    cases.push(("along the domain edge", s, vec![10.0, 0.0, 30.0, 0.0]));

    for (label, s, cps) in cases {
        let mut g = gpu(&s);
        let cpu = eval_all(&mut CpuEvaluator::new(&s), &cps, 1)[0];
        let q = eval_all(&mut g, &cps, 1)[0];
        assert_eq!(cpu.failure, q.failure, "{label}: cpu {cpu:?} gpu {q:?}");
        match (cpu.travel_time_s, q.travel_time_s) {
            (Some(a), Some(b)) => assert!((a - b).abs() <= COST_RTOL * a, "{label}: {a} vs {b}"),
            (a, b) => assert_eq!(a.is_some(), b.is_some(), "{label}"),
        }
    }
}

pub fn stage_by_stage_parity_of_points_and_arrival_times() {
    let s = bundled("paper-moving");
    let mut g = gpu(&s);
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 3, 5);
    let m2 = 2 * s.path.control_points;
    let cpu = CpuEvaluator::new(&s);
    for i in 0..3 {
        let path = &cps[i * m2..(i + 1) * m2];
        let tr = cpu.trace(path);
        let asdplan::evaluation::gpu::GpuTrace {
            points: pts,
            times_s: times,
            ..
        } = g.trace(path).unwrap();
        assert_eq!(pts.len(), tr.points.len());
        // Stage 1: spline points, to f32's rounding of coordinates up to 100 cells.
        const POINT_TOL_CELLS: f64 = 1e-4;
        for (a, b) in pts.iter().zip(&tr.points) {
            assert!(
                (a[0] - b[0]).abs() < POINT_TOL_CELLS && (a[1] - b[1]).abs() < POINT_TOL_CELLS,
                "{a:?} {b:?}"
            );
        }
        // Stage 2: arrival times (the scan over segment times).
        let want = tr.times_s.unwrap();
        for (k, (a, b)) in times.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() <= COST_RTOL * b.max(1.0),
                "point {k}: {a} vs {b}"
            );
        }
    }
}

pub fn the_shader_matches_its_cpu_port_stage_by_stage() {
    // The port (`evaluate_wgsl`) runs the shader's own f32 steps in the same order, so the
    // two differ only where the device's exp, sqrt or fused multiply-adds round otherwise:
    // ten times tighter than the f64 reference's tolerance.
    use asdplan::evaluation::context::Context;
    use asdplan::evaluation::gpu::evaluate_wgsl;
    let s = bundled("paper-moving");
    let mut g = gpu(&s);
    let p = asdplan::evaluation::gpu::pack::pack(&s.current, &Context::new(&s));
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 4, 9);
    let m2 = 2 * s.path.control_points;
    for i in 0..4 {
        let path = &cps[i * m2..(i + 1) * m2];
        let rel = evaluate_wgsl::relative(s.start, path, 2);
        let (port, port_trace) = evaluate_wgsl::evaluate(&p, &rel);
        let asdplan::evaluation::gpu::GpuTrace {
            points: pts,
            times_s: times,
            ..
        } = g.trace(path).unwrap();
        for (k, (q, (a, t))) in port_trace.iter().zip(pts.iter().zip(&times)).enumerate() {
            let want = [q[0] as f64 + s.start[0], q[1] as f64 + s.start[1]];
            assert!(
                (a[0] - want[0]).abs() < 1e-5 && (a[1] - want[1]).abs() < 1e-5,
                "path {i} point {k}: gpu {a:?} port {want:?}"
            );
            let tq = q[2] as f64;
            assert!(
                (t - tq).abs() <= 1e-5 * tq.max(1.0),
                "path {i} tau {k}: {t} vs {tq}"
            );
        }
        let q = eval_all(&mut g, path, 1)[0];
        let e = asdplan::evaluation::gpu::pack::to_evaluation(&port);
        assert_eq!(q.failure, e.failure, "path {i}");
        let (a, b) = (q.travel_time_s.unwrap(), e.travel_time_s.unwrap());
        assert!((a - b).abs() <= 1e-5 * b, "path {i}: gpu {a} port {b}");
    }
}

pub fn a_population_split_over_several_dispatches_matches_one_dispatch() {
    let s = bundled("paper-fixed");
    let one = gpu(&s);
    let mut one = one;
    let mut many = GpuEvaluator::new(&s, AdapterChoice::Any)
        .unwrap()
        .with_max_paths_per_dispatch(64);
    let n = 300;
    assert_eq!(many.dispatches_for(n), 5);
    let cps = random_population(&s, n, 23);
    let a = eval_all(&mut one, &cps, n);
    let b = eval_all(&mut many, &cps, n);
    assert_eq!(a, b);
    // And the buffers are reused for a smaller generation, then grown for a larger one.
    let small = eval_all(&mut many, &cps[..10 * 24], 10);
    assert_eq!(&small[..], &a[..10]);
    let big_cps = random_population(&s, 700, 24);
    let big = eval_all(&mut many, &big_cps, 700);
    assert_eq!(big, eval_all(&mut one, &big_cps, 700));
    assert_parity(&s, &mut many, &cps, "multi-dispatch");
}

pub fn a_two_dimensional_grid_of_workgroups_covers_every_path_once() {
    // Above 65,535 paths the workgroups form a 2-D grid; cap a dimension at 50 to take that
    // path with 301 paths (a 50 x 7 grid, 49 workgroups idle).
    let s = bundled("paper-fixed");
    let mut flat = gpu(&s);
    let mut grid = GpuEvaluator::new(&s, AdapterChoice::Any)
        .unwrap()
        .with_max_workgroups_per_dimension(50);
    let cps = random_population(&s, 301, 31);
    assert_eq!(
        eval_all(&mut grid, &cps, 301),
        eval_all(&mut flat, &cps, 301)
    );
}

pub fn gpu_results_are_deterministic() {
    let s = bundled("paper-propagated");
    let mut g = gpu(&s);
    let cps = random_population(&s, 128, 3);
    let a = eval_all(&mut g, &cps, 128);
    let b = eval_all(&mut g, &cps, 128);
    assert_eq!(a, b);
}

/// A mission re-plans on one GPU evaluator: after `set_scenario` it costs paths exactly as
/// an evaluator made for the new scenario does, whether the new scenario fits the old
/// buffers (moved start and obstacles, overwritten in place) or not (one obstacle more).
pub fn a_new_scenario_on_the_same_device_costs_as_a_fresh_evaluator() {
    let s = bundled("paper-moving");
    let cps = random_population(&s, 96, 5);
    let mut g = gpu(&s);
    let before = eval_all(&mut g, &cps, 96);
    let mut moved = s.clone();
    moved.start = [5.0, 3.0];
    moved.obstacles[0].center[0] += 4.0;
    moved.obstacles[1].velocity_mps = [0.5, -0.5];
    let mut more = moved.clone();
    more.obstacles
        .push(obstacle([30.0, 40.0], 1.5, 0.0, [0.0, 0.0]));
    for next in [&moved, &more] {
        g.set_scenario(next).unwrap();
        let reused = eval_all(&mut g, &cps, 96);
        let fresh = eval_all(&mut gpu(next), &cps, 96);
        assert_eq!(reused, fresh);
        assert_ne!(reused, before, "the new scenario is the one evaluated");
    }
}

pub fn the_bench_splits_a_generation_into_host_and_device_time() {
    let s = bundled("paper-open");
    let mut g = gpu(&s);
    // 300 paths: the control points span several conversion leaves and a partial one.
    let r = asdplan::studies::bench::measure(&s, &mut g, 300, 1).unwrap();
    let host = r
        .host_ms_per_generation
        .expect("a device backend reports its host time");
    assert!(host >= 0.0 && host < r.ms_per_generation, "{r:?}");
    let device = g.last_device_s().unwrap();
    // The last call was the timed one: its device time lies within its wall time.
    assert!(device > 0.0 && device * 1e3 <= r.ms_per_generation, "{r:?}");
}

pub fn a_ga_run_on_the_gpu_is_close_to_the_cpu_run() {
    let mut s = bundled("paper-fixed");
    s.path.knots = 300;
    let mut g = gpu(&s);
    let set = PlanSettings {
        algorithm: Algorithm::Ga(Default::default()),
        population: 60,
        iterations: 20,
        seed: 4,
        ..PlanSettings::default()
    };
    let on_gpu = plan(&s, &set, &mut g, &mut NoObserver).unwrap();
    let on_cpu = plan(&s, &set, &mut CpuEvaluator::new(&s), &mut NoObserver).unwrap();
    assert!(on_gpu.best.feasible() && on_cpu.best.feasible());
    let (a, b) = (on_gpu.best.cost_s, on_cpu.best.cost_s);
    assert!((a - b).abs() <= 0.01 * b, "gpu {a} vs cpu {b}");
    // The GPU's best path, re-timed by the reference, is what the GPU said it was.
    let again = CpuEvaluator::new(&s).trace(&on_gpu.best_points).evaluation;
    assert!(again.feasible());
    assert!((again.cost_s - a).abs() <= COST_RTOL * a);
}

pub fn lockstep_runs_share_one_dispatch_and_match_runs_alone() {
    let mut s = bundled("paper-open");
    s.path.knots = 200;
    let mut g = gpu(&s);
    let sets: Vec<PlanSettings> = (0..3)
        .map(|seed| PlanSettings {
            algorithm: Algorithm::Qpso(Default::default()),
            population: 40,
            iterations: 8,
            seed,
            ..PlanSettings::default()
        })
        .collect();
    let together = asdplan::planning::opt::plan_lockstep(&s, &sets, &mut g, &mut |_, _| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    for (k, set) in sets.iter().enumerate() {
        let alone = plan(&s, set, &mut g, &mut NoObserver).unwrap();
        assert_eq!(together[k].best_genes, alone.best_genes, "run {k}");
    }
}

/// `asdplan eval SCENARIO PATHS --backend BACKEND`'s JSON. ASDPLAN_BIN: the binary beside a
/// test binary copied to another machine.
pub fn eval_through_binary(
    scenario: &std::path::Path,
    paths: &std::path::Path,
    backend: &str,
) -> serde_json::Value {
    let bin = std::env::var("ASDPLAN_BIN").unwrap_or(env!("CARGO_BIN_EXE_asdplan").into());
    let o = std::process::Command::new(&bin)
        .args([
            "eval",
            scenario.to_str().unwrap(),
            paths.to_str().unwrap(),
            "--backend",
            backend,
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

pub fn eval_through_the_binary_on_the_gpu_backend() {
    let s = bundled("paper-fixed");
    gpu(&s);
    let dir = tempfile::tempdir().unwrap();
    let cps = random_population(&s, 5, 2);
    let paths: Vec<Vec<[f64; 2]>> = cps
        .chunks(24)
        .map(|p| p.chunks(2).map(|q| [q[0], q[1]]).collect())
        .collect();
    let file = dir.path().join("p.json");
    std::fs::write(&file, serde_json::json!({ "paths": paths }).to_string()).unwrap();
    let scen = testkit::root().join("scenarios/paper-fixed.toml");
    let run = |backend: &str| eval_through_binary(&scen, &file, backend);
    let (g, c) = (run("gpu"), run("cpu"));
    for (a, b) in g["results"]
        .as_array()
        .unwrap()
        .iter()
        .zip(c["results"].as_array().unwrap())
    {
        assert_eq!(a["reason"], b["reason"]);
        let (x, y) = (
            a["travel_time_s"].as_f64().unwrap(),
            b["travel_time_s"].as_f64().unwrap(),
        );
        assert!((x - y).abs() <= COST_RTOL * y);
    }
}

pub fn the_graph_baselines_spline_path_is_feasible_on_the_gpu_too() {
    // The baseline keeps its paths 0.001 cells (MODEL.md §12's threshold) from the discs it
    // is pressed against, so the GPU's f32 must agree that they are clear.
    let s = bundled("paper-fixed");
    let mut g = gpu(&s);
    let b =
        asdplan::planning::graph::baseline(&s, &asdplan::planning::graph::GraphSettings::default())
            .unwrap();
    assert!(!b.obstacles_at_margin.is_empty());
    let cps = &b.spline.control_points;
    // The spline family's best is pressed against a disc too: within a few margins of it.
    let mg = margins(CpuEvaluator::new(&s).context(), cps);
    assert!(
        mg.obstacle_cells >= 1e-3 && mg.obstacle_cells < 0.01,
        "{mg:?}"
    );
    let cpu = eval_all(&mut CpuEvaluator::new(&s), cps, 1)[0];
    let gpu = eval_all(&mut g, cps, 1)[0];
    assert!(cpu.feasible() && gpu.feasible(), "cpu {cpu:?} gpu {gpu:?}");
    assert!((cpu.cost_s - gpu.cost_s).abs() <= COST_RTOL * cpu.cost_s);
    assert_eq!(cpu.cost_s, b.spline.cost_s());
}

pub fn a_time_varying_grid_is_walked_per_path_as_the_port_walks_it() {
    // The GPU runs `evaluate_walk` (an invocation per path) on a time-varying grid; its
    // trace matches the port's walk point by point, and the tiled walk it replaced agrees.
    use asdplan::evaluation::context::Context;
    use asdplan::evaluation::gpu::evaluate_wgsl;
    let (s, cps, n) = crate::grids::load("cmems");
    let mut g = gpu(&s);
    let p = asdplan::evaluation::gpu::pack::pack(&s.current, &Context::new(&s));
    let m2 = 2 * s.path.control_points;
    for i in 0..4 {
        let path = &cps[i * m2..(i + 1) * m2];
        let rel = evaluate_wgsl::relative(s.start, path, 2);
        let (_, port_trace) = evaluate_wgsl::evaluate_walk(&p, &rel);
        let asdplan::evaluation::gpu::GpuTrace {
            points: pts,
            times_s: times,
            ..
        } = g.trace(path).unwrap();
        assert_eq!(pts.len(), port_trace.len());
        for (k, (q, t)) in port_trace.iter().zip(&times).enumerate() {
            let tq = q[2] as f64;
            assert!(
                (t - tq).abs() <= 1e-5 * tq.max(1.0),
                "path {i} tau {k}: {t} vs {tq}"
            );
        }
    }
    let walked = eval_all(&mut g, &cps, n);
    g.set_tile_walk(true);
    let tiled = eval_all(&mut g, &cps, n);
    for (i, (a, b)) in walked.iter().zip(&tiled).enumerate() {
        assert_eq!(a.failure, b.failure, "path {i}");
        if let (Some(x), Some(y)) = (a.travel_time_s, b.travel_time_s) {
            assert!((x - y).abs() <= 1e-5 * x, "path {i}: {x} vs {y}");
        }
    }
}

/// The default search with `budget` evaluations and no baseline, on the GPU; checks that
/// the result says the GPU searched.
pub fn plan_on_gpu(s: &Scenario, budget: u64) -> asdplan::PlanResult {
    use asdplan::planning::{PlanOptions, SearchOptions, Silent, plan_with};
    let options = PlanOptions {
        search: SearchOptions {
            budget: Some(budget),
            ..Default::default()
        },
        baseline: None,
        ..Default::default()
    };
    let r = plan_with(s, &options, &mut gpu(s), &mut Silent).unwrap();
    let c = r.confirmation.as_ref().unwrap();
    assert!(c.searched_on.starts_with("gpu"), "{c:?}");
    r
}

/// The answer of a plan searched on the GPU is the f64 CPU's (issue: a GPU plan the CPU
/// called a collision): `result.json` says which evaluator searched and that the CPU
/// confirmed it, the CPU re-times the answer to the same bits, and the path keeps the
/// search's clearance from every disc (checked in f64 at half of it).
pub fn a_plan_searched_on_the_gpu_is_confirmed_by_the_cpu() {
    let s = bundled("paper-fixed");
    let r = plan_on_gpu(&s, 4000);
    let c = r.confirmation.as_ref().unwrap();
    assert_eq!(
        (c.confirmed_on.as_str(), c.clearance_cells),
        ("cpu (f64)", 1e-3)
    );
    assert!(c.candidates >= 1);
    assert!(r.feasible, "{:?}", r.reason);
    let cps: Vec<f64> = r.control_points_cells.iter().flatten().copied().collect();
    let again = CpuEvaluator::new(&s).trace(&cps).evaluation;
    assert!(again.feasible());
    assert_eq!(
        Some(again.cost_s.to_bits()),
        r.best_cost_s.map(f64::to_bits)
    );
    let mut wider = s.clone();
    for o in &mut wider.obstacles {
        o.sigma += 0.25 * c.clearance_cells;
    }
    assert!(CpuEvaluator::new(&wider).trace(&cps).evaluation.feasible());
}

/// MODEL.md §21's limits on the GPU backend: the same verdicts as the CPU's on the open
/// field's straight path (no current: 70.2 km at 5 m/s, 14,048 s), with a deadline just
/// before and just after the arrival and a battery just below and above its energy; the
/// energy within f32's rounding of the CPU's.
pub fn the_mission_limits_give_the_same_verdicts_on_the_gpu() {
    use asdplan::model::endurance::{Endurance, Power};
    let mut s = open_scenario(4);
    let cps = straight_control_points(&s);
    let t = {
        let mut out = [Evaluation::UNEVALUATED];
        CpuEvaluator::new(&s).evaluate(&cps, &mut out).unwrap();
        out[0].travel_time_s.unwrap()
    };
    let power = Some(Power::new(20.0, 100.0, s.speed_mps));
    let wh = t * 120.0 / 3600.0;
    let cases = [
        (Some(t * 0.999), None, Some("late")),
        (Some(t * 1.001), None, None),
        (None, Some(wh * 0.999), Some("battery")),
        (None, Some(wh * 1.001), None),
    ];
    for (deadline_s, battery_wh, want) in cases {
        s.endurance = Endurance {
            power,
            battery_wh,
            deadline_s,
            speed_range_mps: None,
        };
        let (mut c, mut g) = ([Evaluation::UNEVALUATED], [Evaluation::UNEVALUATED]);
        CpuEvaluator::new(&s).evaluate(&cps, &mut c).unwrap();
        gpu(&s).evaluate(&cps, &mut g).unwrap();
        for (who, e) in [("cpu", c[0]), ("gpu", g[0])] {
            assert_eq!(
                e.failure.map(|f| f.as_str()),
                want,
                "{who} {deadline_s:?} {battery_wh:?}"
            );
        }
    }
}
