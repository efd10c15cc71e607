//! Ensembles (MODEL.md §20) on the GPU: the five-member jet forecast's members each on the
//! GPU evaluator, combined as on the CPU; reasons, failing members and the objective's cost
//! as the CPU's within §12.

use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::evaluation::ensemble::{EnsembleEvaluator, EnsembleObjective, member_scenarios};
use asdplan::model::schemes::Scheme;
use asdplan::{Evaluation, Evaluator, Scenario};

use crate::gpu;
use crate::parity::population;

pub fn an_ensemble_costs_on_the_gpu_as_on_the_cpu() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("tests/data/ensemble/jet.toml")).unwrap();
    let members = member_scenarios(&s).unwrap();
    assert_eq!(members.len(), 5);
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 256, 5);
    let n = cps.len() / (2 * s.path.control_points);
    for objective in [EnsembleObjective::Mean, EnsembleObjective::Cvar(80)] {
        let cpu: Vec<Box<dyn Evaluator>> = (members.iter())
            .map(|m| Box::new(CpuEvaluator::new(m)) as Box<dyn Evaluator>)
            .collect();
        let gpus: Vec<Box<dyn Evaluator>> = (members.iter())
            .map(|m| Box::new(gpu(m)) as Box<dyn Evaluator>)
            .collect();
        let (mut c, mut g) = (
            EnsembleEvaluator::new(cpu, objective),
            EnsembleEvaluator::new(gpus, objective),
        );
        let (mut a, mut b) = (
            vec![Evaluation::UNEVALUATED; n],
            vec![Evaluation::UNEVALUATED; n],
        );
        c.evaluate(&cps, &mut a).unwrap();
        g.evaluate(&cps, &mut b).unwrap();
        let (mut feasible, mut failing) = (0, 0);
        for i in 0..n {
            assert_eq!(a[i].failure, b[i].failure, "path {i}");
            let first = |e: &EnsembleEvaluator| e.members(i).position(|m| !m.feasible());
            assert_eq!(first(&c), first(&g), "path {i}: the failing member");
            if a[i].feasible() {
                feasible += 1;
                let (x, y) = (a[i].cost_s, b[i].cost_s);
                assert!(
                    (x - y).abs() <= crate::COST_RTOL * x,
                    "path {i}: {x} vs {y}"
                );
            } else {
                failing += 1;
            }
        }
        assert!(
            feasible > 10 && failing > 10,
            "{feasible} feasible, {failing} failing"
        );
    }
}

/// `members` evaluations of every path of `cps` by `e`, member by member.
fn each_member(e: &EnsembleEvaluator, n: usize, members: usize) -> Vec<Vec<Evaluation>> {
    (0..members)
        .map(|k| (0..n).map(|i| e.member_evaluation(i, k).unwrap()).collect())
        .collect()
}

/// Asserts that `got` and `want` (`[member][path]`) agree bit for bit, reasons and costs;
/// returns how many of `got`'s evaluations are feasible.
fn assert_same_bits(got: &[Vec<Evaluation>], want: &[Vec<Evaluation>], what: &str) -> usize {
    let mut feasible = 0;
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for (i, (a, b)) in g.iter().zip(w).enumerate() {
            assert_eq!(a.failure, b.failure, "{what}: member {k} path {i}");
            assert_eq!(
                a.cost_s.to_bits(),
                b.cost_s.to_bits(),
                "{what}: member {k} path {i}: {a:?} vs {b:?}"
            );
            feasible += usize::from(a.feasible());
        }
    }
    feasible
}

/// The members' evaluations of a population by per-member GPU evaluators (one dispatch
/// each).
fn per_member_gpus(members: &[Scenario], cps: &[f64], tile_walk: bool) -> Vec<Vec<Evaluation>> {
    let n = cps.len() / (members[0].dims() * members[0].path.control_points);
    (members.iter())
        .map(|m| {
            let mut g = gpu(m);
            g.set_tile_walk(tile_walk);
            let mut out = vec![Evaluation::UNEVALUATED; n];
            g.evaluate(cps, &mut out).unwrap();
            out
        })
        .collect()
}

pub fn every_member_in_one_dispatch_is_each_member_alone_bit_for_bit() {
    use asdplan::evaluation::backend::Backend;
    use asdplan::evaluation::ensemble::ensemble_evaluator;
    use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("tests/data/ensemble/jet.toml")).unwrap();
    let members = member_scenarios(&s).unwrap();
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 200, 9);
    let n = cps.len() / (2 * s.path.control_points);
    // Both kernels: an invocation per path and member, and (the tiled walk) a workgroup.
    for tile_walk in [false, true] {
        let want = per_member_gpus(&members, &cps, tile_walk);
        // 200 paths in dispatches of 64: four dispatches of 64 x 5 invocations.
        for cap in [None, Some(64)] {
            let mut joint = GpuEvaluator::for_members(&members, AdapterChoice::Any)
                .unwrap()
                .expect("a 2-D ensemble packs for one dispatch");
            joint.set_tile_walk(tile_walk);
            if let Some(c) = cap {
                joint = joint.with_max_paths_per_dispatch(c);
                assert_eq!(joint.dispatches_for(n), 4);
            }
            let mut e = EnsembleEvaluator::joint(joint, EnsembleObjective::Worst, None);
            assert!(e.one_dispatch() && e.describe().contains("5 members in one dispatch"));
            let mut out = vec![Evaluation::UNEVALUATED; n];
            e.evaluate(&cps, &mut out).unwrap();
            let got = each_member(&e, n, 5);
            assert_same_bits(&got, &want, &format!("tile walk {tile_walk}, cap {cap:?}"));
        }
    }
    // The backend's choice for `--backend gpu` is the one dispatch; re-bound to the
    // ensemble an hour on (a mission's re-plan), it costs as a fresh evaluator does.
    let mut e = ensemble_evaluator(Backend::Gpu, &s, EnsembleObjective::Mean)
        .unwrap()
        .unwrap();
    assert!(e.one_dispatch());
    let mut before = vec![Evaluation::UNEVALUATED; n];
    e.evaluate(&cps, &mut before).unwrap();
    let later = asdplan::planning::mission::observe(&s, &s, (3600.0, None), s.start, None);
    e.set_scenario(&later).unwrap();
    let mut fresh = ensemble_evaluator(Backend::Gpu, &later, EnsembleObjective::Mean)
        .unwrap()
        .unwrap();
    let (mut a, mut b) = (
        vec![Evaluation::UNEVALUATED; n],
        vec![Evaluation::UNEVALUATED; n],
    );
    e.evaluate(&cps, &mut a).unwrap();
    fresh.evaluate(&cps, &mut b).unwrap();
    let moved = (0..n).filter(|&i| a[i].cost_s != before[i].cost_s).count();
    // (Of those feasible: the rest cost infinity either way.)
    assert!(
        moved > n / 10,
        "an hour on, {moved} of {n} paths cost otherwise"
    );
    for i in 0..n {
        assert_eq!(a[i].cost_s.to_bits(), b[i].cost_s.to_bits(), "path {i}");
    }
}

/// The one dispatch in every reader layout (MODEL.md §20's member dimension inside one
/// file: geographic, projected, curvilinear, a C-grid, and a 3-D z-level forecast), each
/// member's results those of its own GPU evaluator bit for bit: the curvilinear lookup's
/// buckets are member 0's geometry, each member's land its own, a 3-D member's every
/// level its own.
pub fn every_layouts_members_in_one_dispatch_are_each_member_alone() {
    use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    for name in ["cmems", "lcc-east", "curvilinear", "croco", "zlevel-tide"] {
        let text =
            std::fs::read_to_string(root.join(format!("tests/data/grids/{name}.toml"))).unwrap();
        let file = root.join(format!("tests/data/ensemble/layouts/{name}-members.nc"));
        let text = text.replace(
            &format!("file = \"{name}.nc\""),
            &format!("file = \"{}\"", file.display()),
        );
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let s = Scenario::load(&path).unwrap();
        let members = member_scenarios(&s).expect("a member dimension");
        assert_eq!(members.len(), 3, "{name}");
        let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 128, 3);
        let n = cps.len() / (s.dims() * s.path.control_points);
        let want = per_member_gpus(&members, &cps, false);
        let joint = GpuEvaluator::for_members(&members, AdapterChoice::Any)
            .unwrap()
            .unwrap();
        let mut e = EnsembleEvaluator::joint(joint, EnsembleObjective::Mean, None);
        let mut out = vec![Evaluation::UNEVALUATED; n];
        e.evaluate(&cps, &mut out).unwrap();
        let got = each_member(&e, n, 3);
        let feasible = assert_same_bits(&got, &want, name);
        assert!(feasible > 0, "{name}: no feasible path");
    }
}

/// A steady ensemble (each jet member cut to its first frame): the kernel a hardware GPU
/// runs for steady fields (`evaluate`, a workgroup per path and member, the grid summed
/// into `current_at`) and the per-path walk, in one dispatch, give each member's own GPU
/// evaluator's results bit for bit.
pub fn a_steady_ensemble_in_one_dispatch_is_each_member_alone() {
    use asdplan::evaluation::gpu::{AdapterChoice, GpuEvaluator};
    use std::sync::Arc;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = Scenario::load(&root.join("tests/data/ensemble/jet.toml")).unwrap();
    let steady: Vec<_> = (s.current.members.as_ref().unwrap().iter())
        .map(|g| {
            let mut g = (**g).clone();
            let nodes = g.nx() * g.ny();
            g.times_s.truncate(1);
            g.u.truncate(nodes);
            g.v.truncate(nodes);
            Arc::new(g)
        })
        .collect();
    s.current.grid = Some(Arc::new(asdplan::model::field::ensemble::mean(&steady)));
    s.current.members = Some(Arc::new(steady));
    let members = member_scenarios(&s).unwrap();
    assert!(members.iter().all(|m| m.current.is_steady()));
    let cps = population(&s, Scheme::Asd { per_annulus: 1 }, 128, 4);
    let n = cps.len() / (2 * s.path.control_points);
    for tile_walk in [true, false] {
        let want = per_member_gpus(&members, &cps, tile_walk);
        let mut joint = GpuEvaluator::for_members(&members, AdapterChoice::Any)
            .unwrap()
            .unwrap();
        joint.set_tile_walk(tile_walk);
        assert_eq!(joint.per_path(), !tile_walk);
        let mut e = EnsembleEvaluator::joint(joint, EnsembleObjective::Mean, None);
        let mut out = vec![Evaluation::UNEVALUATED; n];
        e.evaluate(&cps, &mut out).unwrap();
        let got = each_member(&e, n, 5);
        assert_same_bits(&got, &want, &format!("steady, tile walk {tile_walk}"));
        assert!(out.iter().any(|e| e.feasible()), "a path feasible in all");
    }
}
