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
