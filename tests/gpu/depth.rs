//! The GPU evaluator in 3-D (MODEL.md §19) against the f64 reference and the shader's f32
//! port: random depth-gene populations of every scheme on deep-route, the independent
//! Python reading's 40 paths (every reason), the stages with their depths, `eval` through
//! the binary, and a plan searched on the GPU that the CPU confirms.

use crate::{gpu, testkit};

use asdplan::evaluation::context::Context;
use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::evaluation::gpu::{evaluate_wgsl, pack};
use asdplan::model::schemes::{Encoding, Scheme};
use asdplan::{Evaluation, Evaluator, Scenario};
use rand::SeedableRng;
use testkit::bundled;

fn data() -> std::path::PathBuf {
    testkit::root().join("tests/data/depth")
}

/// The reference fixture and its 40 paths.
fn reference() -> (Scenario, Vec<f64>) {
    let s = Scenario::load(&data().join("reference.toml")).unwrap();
    let text = std::fs::read_to_string(data().join("reference.paths.json")).unwrap();
    let cps = asdplan::evaluation::wire::parse_paths(&text, &data(), 5, 3).unwrap();
    (s, cps)
}

fn population(s: &Scenario, scheme: Scheme, n: usize, seed: u64) -> Vec<f64> {
    let enc = Encoding::new(s, scheme).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut genes = vec![0.0; n * enc.genes()];
    enc.random_genes(&mut rng, &mut genes);
    let mut pts = vec![0.0; n * 3 * s.path.control_points];
    enc.to_points(&genes, &mut pts);
    pts
}

/// GPU against CPU path by path ([`crate::parity::assert_parity`], §19's margins in 3-D).
fn assert_parity(s: &Scenario, cps: &[f64], what: &str) -> usize {
    crate::parity::assert_parity(s, &mut gpu(s), cps, what)
}

pub fn parity_in_3d_on_depth_gene_populations_and_the_reference_paths() {
    let s = bundled("deep-route");
    for (k, scheme) in [Scheme::Fs, Scheme::Cc, Scheme::Asd { per_annulus: 1 }]
        .into_iter()
        .enumerate()
    {
        let cps = population(&s, scheme, 200, 31 + k as u64);
        let excused = assert_parity(&s, &cps, &format!("deep-route {scheme:?}"));
        assert!(excused <= 2, "{scheme:?}: {excused} of 200 excused");
    }
    let (s, cps) = reference();
    let excused = assert_parity(&s, &cps, "reference");
    assert!(excused <= 1, "reference: {excused} of 40 excused");
}

/// z-level grids (MODEL.md §19's lookups: bilinear per level, linear in depth, the 8-corner
/// land rule): steady (zlevel), time-varying (zlevel-tide: walked per path, and the tiled
/// walk agreeing with it), curvilinear (curvilinear-zlevel) and a C-grid on s-coordinates
/// resampled onto depths (croco-s).
pub fn parity_on_z_level_grids_steady_and_time_varying() {
    for name in ["zlevel", "zlevel-tide", "curvilinear-zlevel", "croco-s"] {
        let s =
            Scenario::load(&testkit::root().join(format!("tests/data/grids/{name}.toml"))).unwrap();
        for (k, scheme) in [Scheme::Fs, Scheme::Asd { per_annulus: 1 }]
            .into_iter()
            .enumerate()
        {
            let cps = population(&s, scheme, 200, 41 + k as u64);
            let excused = assert_parity(&s, &cps, &format!("{name} {scheme:?}"));
            assert!(excused <= 2, "{name} {scheme:?}: {excused} of 200 excused");
        }
    }
    let s = Scenario::load(&testkit::root().join("tests/data/grids/zlevel-tide.toml")).unwrap();
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 128, 5);
    let mut g = gpu(&s);
    let mut walked = vec![Evaluation::UNEVALUATED; 128];
    g.evaluate(&cps, &mut walked).unwrap();
    g.set_tile_walk(true);
    let mut tiled = vec![Evaluation::UNEVALUATED; 128];
    g.evaluate(&cps, &mut tiled).unwrap();
    for (i, (a, b)) in walked.iter().zip(&tiled).enumerate() {
        assert_eq!(a.failure, b.failure, "path {i}");
        if let (Some(x), Some(y)) = (a.travel_time_s, b.travel_time_s) {
            assert!((x - y).abs() <= 1e-5 * x, "path {i}: {x} vs {y}");
        }
    }
}

pub fn the_3d_shader_matches_its_port_and_the_reference_stage_by_stage() {
    let s = bundled("deep-route");
    let mut g = gpu(&s);
    let ctx = Context::new(&s);
    let p = pack::pack(&s.current, &ctx);
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 4, 7);
    let m3 = 3 * s.path.control_points;
    for (i, path) in cps.chunks(m3).enumerate() {
        let tr = g.trace(path).unwrap();
        let (port, port_trace) =
            evaluate_wgsl::evaluate(&p, &evaluate_wgsl::relative(s.start, path, 3));
        let reference = CpuEvaluator::new(&s).trace(path);
        let depths = reference.depths_m.as_ref().unwrap();
        assert_eq!(tr.points.len(), depths.len());
        for k in 0..depths.len() {
            let q = port_trace[k];
            // Stage 1: points and depths, against the port (f32, same steps) and the f64
            // reference.
            let want = [q[0] as f64 + s.start[0], q[1] as f64 + s.start[1]];
            let a = tr.points[k];
            assert!(
                (a[0] - want[0]).abs() < 1e-5 && (a[1] - want[1]).abs() < 1e-5,
                "path {i} point {k}"
            );
            assert!(
                (tr.depths_m[k] - q[3] as f64).abs() < 1e-4,
                "path {i} depth {k}"
            );
            assert!(
                (tr.depths_m[k] - depths[k]).abs() < 1e-3,
                "path {i} depth {k} vs f64"
            );
            // Stage 2: arrival times.
            let tq = q[2] as f64;
            assert!(
                (tr.times_s[k] - tq).abs() <= 1e-5 * tq.max(1.0),
                "path {i} tau {k}"
            );
        }
        if let Some(times) = &reference.times_s {
            let (a, b) = (tr.times_s[depths.len() - 1], times[depths.len() - 1]);
            assert!((a - b).abs() <= 1e-4 * b, "path {i}: {a} vs {b}");
        }
        let mut e = [Evaluation::UNEVALUATED];
        g.evaluate(path, &mut e).unwrap();
        assert_eq!(e[0].failure, pack::to_evaluation(&port).failure, "path {i}");
    }
}

pub fn eval_of_3d_paths_through_the_binary_on_the_gpu_backend() {
    let file = data().join("reference.paths.json");
    let scen = data().join("reference.toml");
    let run = |backend: &str| crate::parity::eval_through_binary(&scen, &file, backend);
    let (g, c) = (run("gpu"), run("cpu"));
    let (g, c) = (
        g["results"].as_array().unwrap(),
        c["results"].as_array().unwrap(),
    );
    assert_eq!(g.len(), 40);
    for (i, (a, b)) in g.iter().zip(c).enumerate() {
        assert_eq!(a["reason"], b["reason"], "path {i}");
        match (a["travel_time_s"].as_f64(), b["travel_time_s"].as_f64()) {
            (Some(x), Some(y)) => assert!((x - y).abs() <= 1e-4 * y, "path {i}: {x} vs {y}"),
            (None, None) => {}
            other => panic!("path {i}: {other:?}"),
        }
    }
}

/// The default search on the GPU finds deep-route's deep path as the CPU does, and the
/// CPU confirms the answer to the bit (MODEL.md §12's confirmation, in 3-D).
pub fn a_3d_plan_searched_on_the_gpu_finds_the_deep_route_and_the_cpu_confirms_it() {
    let s = bundled("deep-route");
    let r = crate::parity::plan_on_gpu(&s, 20_000);
    assert!(r.feasible, "{:?}", r.reason);
    let cost = r.best_cost_s.unwrap();
    // The straight surface line takes 298,220 s and collides; a hand-made line at 300 m
    // 60,167 s; the CPU's default plan 50,605 s.
    assert!(cost < 62_000.0, "{cost}");
    let cps: Vec<f64> = r.control_points_cells.iter().flatten().copied().collect();
    assert_eq!(cps.len(), 3 * s.path.control_points);
    let again = CpuEvaluator::new(&s).trace(&cps).evaluation;
    assert_eq!(
        Some(again.cost_s.to_bits()),
        r.best_cost_s.map(f64::to_bits)
    );
}
