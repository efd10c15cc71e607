//! The GPU evaluator against the CPU reference (MODEL.md §12), on whatever adapter exists:
//! lavapipe in CI. Without an adapter these tests skip loudly, unless
//! `ASDPLAN_REQUIRE_GPU=1`, which turns a missing adapter into a failure.

use asdplan::bench::random_population;
use asdplan::cpu::CpuEvaluator;
use asdplan::gpu::{AdapterChoice, GpuEvaluator, gpu_required};
use asdplan::testkit::bundled;
use asdplan::{Evaluation, Evaluator, Scenario};

/// The GPU evaluator for `s`, or `None` (after a loud message) when the tests may skip.
fn gpu(s: &Scenario) -> Option<GpuEvaluator> {
    match GpuEvaluator::new(s, AdapterChoice::Any) {
        Ok(g) => Some(g),
        Err(e) if !gpu_required() => {
            eprintln!(
                "\n*** SKIPPING GPU TEST: {e} (set ASDPLAN_REQUIRE_GPU=1 to fail instead) ***\n"
            );
            None
        }
        Err(e) => panic!("ASDPLAN_REQUIRE_GPU=1 but no GPU evaluator: {e}"),
    }
}

#[test]
fn smoke() {
    let s = bundled("paper-fixed");
    let Some(mut g) = gpu(&s) else { return };
    eprintln!("adapter: {}", g.adapter_label());
    let cps = random_population(&s, 50, 1);
    let mut a = vec![Evaluation::UNEVALUATED; 50];
    let mut b = vec![Evaluation::UNEVALUATED; 50];
    g.evaluate(&cps, &mut a).unwrap();
    CpuEvaluator::new(&s).evaluate(&cps, &mut b).unwrap();
    for (x, y) in a.iter().zip(&b) {
        eprintln!("{:?} {:?}", x, y);
    }
}
