//! Gridded, time-varying currents from NetCDF on the GPU (MODEL.md §15): the fixtures'
//! paths against the CPU reference.

use asdplan::evaluation::cpu::{CpuEvaluator, margins};

use crate::grids::{CURVILINEAR, FIXTURES, evaluate, load};
use crate::{COST_RTOL, gpu};

/// The gridded fixtures (lon/lat, HYCOM-like, projected, mapped, curvilinear, C-grid;
/// time-varying, with land): the GPU agrees with the CPU on every path (MODEL.md §12 and
/// §15's exemptions aside).
pub fn gpu_agrees_with_cpu_on_every_fixture() {
    for name in FIXTURES.iter().chain(&CURVILINEAR) {
        let (s, cps, n) = load(name);
        let mut g = gpu(&s);
        let cpu_ev = CpuEvaluator::new(&s);
        let cpu = evaluate(&mut CpuEvaluator::new(&s), &cps, n);
        let gpu = evaluate(&mut g, &cps, n);
        // Each path's control points: 2 or 3 coordinates each (z-level fixtures are 3-D).
        let per = s.dims() * s.path.control_points;
        let mut excused = 0;
        for i in 0..n {
            let (c, q) = (cpu[i], gpu[i]);
            let agree = c.failure == q.failure
                && match (c.travel_time_s, q.travel_time_s) {
                    (Some(a), Some(b)) => (a - b).abs() <= COST_RTOL * a,
                    (None, None) => true,
                    _ => false,
                };
            if !agree {
                let mg = margins(cpu_ev.context(), &cps[i * per..(i + 1) * per]);
                assert!(
                    mg.near_a_limit(),
                    "{name} path {i}: cpu {c:?} gpu {q:?} {mg:?}"
                );
                excused += 1;
            }
        }
        // §12 excuses paths near a limit, not a fixture's worth of them.
        assert!(
            excused * 50 <= n,
            "{name}: {excused} of {n} paths excused, above 2 %"
        );
    }
}
