//! The level set's shader against its CPU reference (MODEL.md §18): the front after each
//! step, node by node, and `T*` on a vortex field with obstacles and on a NetCDF tide.

use asdplan::evaluation::backend::Backend;
use asdplan::planning::levelset::gpu::{Adapters, GpuStepper};
use asdplan::planning::levelset::problem::Problem;
use asdplan::planning::levelset::stencil::CpuFront;
use asdplan::planning::levelset::{self, LevelSetSettings, Stepper};

use crate::testkit::bundled;

pub fn the_shader_steps_the_front_as_its_cpu_reference_does() {
    // From the paper's corner, and from beside the last obstacle, whose edge the front
    // slides along within the 40 steps (the ghosts of `walls.rs` read on both sides).
    let mut beside = bundled("paper-fixed");
    beside.start = [66.0, 70.0];
    for s in [bundled("paper-fixed"), beside] {
        steps_alike(&s);
    }
}

fn steps_alike(s: &asdplan::Scenario) {
    let field = s.current.field();
    let p = Problem::new(s, field.as_ref(), 1.0);
    let t0 = 8.0 * p.lattice.h[0] / p.speed;
    let phi0 = p.initial_front(field.as_ref(), s.domain.cell_size_m, t0);
    let dt = p.time_step(0.5);
    let mut cpu = CpuFront::new(phi0.clone());
    let mut gpu = GpuStepper::new(&p, &phi0, Adapters::Any).unwrap();
    let mut fronts = Vec::new();
    gpu.advance(t0, dt, 40, &mut |t, phi| {
        fronts.push((t, phi.to_vec()));
        true
    })
    .unwrap();
    assert_eq!(fronts.len(), 40);
    let mut t = t0;
    for (step, (tg, g)) in fronts.iter().enumerate() {
        cpu.step(&p, t, dt);
        t += dt;
        assert!((tg - t).abs() < 1e-9);
        let worst = cpu
            .phi
            .iter()
            .zip(g)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // f32 carries phi (cells, up to ~150) to ~1e-5; 40 steps of rounding stay within 1e-3.
        assert!(
            worst < 1e-3,
            "{:?}: step {step}: |cpu - gpu| up to {worst}",
            s.start
        );
    }
}

pub fn the_gpu_finds_the_cpus_optimal_time() {
    for (s, r) in [
        (bundled("paper-fixed"), 1.0),
        (
            asdplan::Scenario::load(&crate::grids::data("tide-uniform.toml")).unwrap(),
            2.0,
        ),
    ] {
        let run = |backend| {
            let settings = LevelSetSettings {
                backend,
                estimate_error: false,
                ..LevelSetSettings::default()
            };
            levelset::solve_at(&s, &settings, r).unwrap()
        };
        let (cpu, gpu) = (run(Backend::Cpu), run(Backend::Gpu));
        assert!(gpu.backend.starts_with("gpu"), "{}", gpu.backend);
        let rel = (gpu.time_s - cpu.time_s).abs() / cpu.time_s;
        assert!(
            rel < 1e-5,
            "{}: cpu {} gpu {}",
            s.name,
            cpu.time_s,
            gpu.time_s
        );
        assert_eq!(gpu.steps, cpu.steps);
    }
}
