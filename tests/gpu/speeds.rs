//! Speed genes on the GPU (MODEL.md §21): each segment at its own through-water speed, the
//! speed spline of the genes at the segment's midpoint parameter, and the energy
//! `sum_i t_i P(V_i)`, in the shader, its f32 port and the f64 reference.

use asdplan::evaluation::context::Context;
use asdplan::evaluation::cpu::CpuEvaluator;
use asdplan::evaluation::gpu::{evaluate_wgsl, pack};
use asdplan::model::endurance::{Endurance, Power};
use asdplan::model::schemes::Scheme;
use asdplan::{Evaluation, Evaluator, Scenario};

use crate::parity::{assert_parity, population};
use crate::{gpu, testkit};

/// The drifting-eddy forecast with land (`tests/data/forecasts`).
fn eddies() -> Scenario {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    Scenario::load(&root.join("tests/data/forecasts/eddies.toml")).unwrap()
}

/// `s` with speed genes in `[lo, hi]` times its speed and the 80 km vehicle's power model.
fn with_speed_genes(mut s: Scenario, lo: f64, hi: f64) -> Scenario {
    s.endurance = Endurance {
        power: Some(Power::new(20.0, 100.0, s.speed_mps)),
        speed_range_mps: Some([lo * s.speed_mps, hi * s.speed_mps]),
        ..s.endurance
    };
    s
}

/// Random populations of every scheme, speeds included, on a vortex field with moving
/// obstacles, the 3-D deep route and a time-varying forecast with land: reasons, times and
/// energies as the CPU's (MODEL.md §12).
pub fn speed_genes_give_the_cpus_times_and_energies() {
    let cases = [
        ("paper-moving", testkit::bundled("paper-moving")),
        ("deep-route", testkit::bundled("deep-route")),
        ("eddies", eddies()),
    ];
    for (name, base) in cases {
        let s = with_speed_genes(base, 0.5, 1.2);
        assert_eq!(s.dims(), 2 + usize::from(s.depth.is_some()) + 1);
        let mut g = gpu(&s);
        assert!(g.per_path(), "{name}: speed genes run the per-path walk");
        for (k, scheme) in [Scheme::Fs, Scheme::Cc, Scheme::Asd { per_annulus: 1 }]
            .into_iter()
            .enumerate()
        {
            let cps = population(&s, scheme, 96, 31 + k as u64);
            let excused = assert_parity(&s, &mut g, &cps, &format!("{name} {scheme:?}"));
            assert!(excused <= 2, "{name} {scheme:?}: {excused} paths excused");
        }
    }
}

/// The port's segment speeds are the reference's (f32 against f64), and a path whose genes
/// are all one speed `v` costs what the scenario at that fixed speed costs, energy
/// `T P(v)` included, on the GPU as on the CPU.
pub fn the_speed_spline_and_a_constant_speed_match_the_fixed_speed_scenario() {
    let base = testkit::bundled("paper-fixed");
    let s = with_speed_genes(base.clone(), 0.6, 1.0);
    let ctx = Context::new(&s);
    let packed = pack::pack(&s.current, &ctx);
    let m = s.path.control_points;
    let mut cps = Vec::new();
    for (j, p) in testkit::straight_control_points(&s).chunks(2).enumerate() {
        cps.extend([
            p[0],
            p[1],
            s.speed_mps * (0.6 + 0.4 * (j as f64 / m as f64)),
        ]);
    }
    let reference = CpuEvaluator::new(&s).trace(&cps);
    let speeds = reference.speeds_mps.as_ref().unwrap();
    let rel = evaluate_wgsl::relative(s.start, &cps, 3);
    for (i, &want) in speeds.iter().enumerate() {
        let got = f64::from(evaluate_wgsl::segment_speed(&packed, &rel, i as u32));
        assert!(
            (got - want).abs() <= 1e-6 * want,
            "segment {i}: {got} vs {want}"
        );
    }
    let v = 0.8 * s.speed_mps;
    let mut fixed = base;
    fixed.speed_mps = v;
    fixed.endurance.power = Some(Power::new(20.0, 100.0 * 0.8f64.powi(3), v));
    let straight = testkit::straight_control_points(&fixed);
    let at_v: Vec<f64> = straight.chunks(2).flat_map(|p| [p[0], p[1], v]).collect();
    let one = |ev: &mut dyn Evaluator, cps: &[f64]| {
        let mut out = [Evaluation::UNEVALUATED];
        ev.evaluate(cps, &mut out).unwrap();
        out[0]
    };
    let want = one(&mut CpuEvaluator::new(&fixed), &straight);
    let t = want.travel_time_s.unwrap();
    let wh = t * (20.0 + 100.0 * 0.8f64.powi(3)) / 3600.0;
    assert!((want.energy_wh.unwrap() - wh).abs() <= 1e-9 * wh);
    for (who, e) in [
        ("cpu", one(&mut CpuEvaluator::new(&s), &at_v)),
        ("gpu", one(&mut gpu(&s), &at_v)),
    ] {
        assert_eq!(e.failure, want.failure, "{who}");
        let (got_t, got_wh) = (e.travel_time_s.unwrap(), e.energy_wh.unwrap());
        assert!((got_t - t).abs() <= 1e-5 * t, "{who}: {got_t} vs {t}");
        assert!((got_wh - wh).abs() <= 1e-5 * wh, "{who}: {got_wh} vs {wh}");
    }
}
