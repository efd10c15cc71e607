//! The evaluator's pipelines: `shaders/evaluate.wgsl` compiled once per device, the
//! bind-group layout its ten bindings need (see the shader's header for their roles), and
//! its two entry points specialised to each kind of scenario met, through the shader's
//! pipeline-overridable constants.
//!
//! Why specialise: lavapipe compiles every branch of a shader into straight-line SIMD code
//! and pays for the branches a scenario never takes (the 3-D segment, a time-varying grid's
//! lookups, the trace writes) on every segment: the paper's 50-vortex field ran 4x faster
//! with them compiled out. A hardware GPU's compiler gains too (fewer registers). The
//! constants only ever repeat what `Params` says, so every kind computes the same
//! arithmetic as the general shader and as its CPU port (`evaluate_wgsl`), which reads
//! `Params` at run time.

use super::SHADERS;
use super::kit::{self, Binding};
use super::layout::Params;

/// The bindings in order: 0 params (uniform); 1 vortices, 2 obstacles, 3-4 spline table, 5
/// control points (read-only storage); 6 results, 7 trace (read-write storage); 8 grid
/// (read-only); 9 the segment window (uniform, a dynamic offset per dispatch).
const BINDINGS: [Binding; 10] = {
    let input = Binding::Storage { read_only: true };
    let output = Binding::Storage { read_only: false };
    [
        Binding::Uniform {
            dynamic: false,
            min_size: 0,
        },
        input,
        input,
        input,
        input,
        input,
        output,
        output,
        input,
        Binding::Uniform {
            dynamic: true,
            min_size: 16,
        },
    ]
};

/// What a pipeline is specialised to: the shader's override constants, each the value of
/// its `Params` twin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kind {
    /// `evaluate_walk` (an invocation per path) rather than `evaluate`.
    pub per_path: bool,
    dims: u32,
    grid_mode: u32,
    curvilinear: bool,
    levels: bool,
    tiled: bool,
    obstacles: bool,
    debug: bool,
    speeds: bool,
}

impl Kind {
    /// The kind of a scenario packed as `p`, run through `evaluate_walk` when `per_path`.
    pub fn of(p: &Params, per_path: bool) -> Kind {
        Kind {
            per_path,
            dims: p.dims,
            grid_mode: p.grid_mode,
            curvilinear: p.grid_curvi == 1,
            levels: p.grid_levels > 0,
            tiled: p.tiles_nx > 0,
            obstacles: p.n_obstacles > 0,
            debug: p.debug != 0,
            speeds: p.speeds != 0,
        }
    }

    /// The override constants, by their names in the shader.
    fn constants(&self) -> [(&'static str, f64); 8] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("DIMS", f64::from(self.dims)),
            ("GRID_MODE", f64::from(self.grid_mode)),
            ("CURVI", flag(self.curvilinear)),
            ("LEVELS", flag(self.levels)),
            ("TILED", flag(self.tiled)),
            ("OBSTACLES", flag(self.obstacles)),
            ("DEBUG", flag(self.debug)),
            ("SPEEDS", flag(self.speeds)),
        ]
    }
}

/// The shader module, its layouts, and a pipeline per kind met so far (a run meets one or
/// two: its scenario's, and the same in debug mode for a trace).
pub struct Pipelines {
    module: wgpu::ShaderModule,
    pub bind_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    built: Vec<(Kind, wgpu::ComputePipeline)>,
}

impl Pipelines {
    pub fn new(device: &wgpu::Device) -> Pipelines {
        // Every loop of the shader is bounded by a count in `params` (segments, spline
        // weights, vortices, obstacles, scan steps, bisection lengths).
        let module = kit::module(device, SHADERS[0].name, SHADERS[0].source, true);
        let bind_layout = kit::bind_layout(device, "evaluate", &BINDINGS);
        let layout = kit::pipeline_layout(device, &bind_layout);
        Pipelines {
            module,
            bind_layout,
            layout,
            built: Vec::new(),
        }
    }

    /// The pipeline of `kind`, compiled the first time it is asked for.
    pub fn get(&mut self, device: &wgpu::Device, kind: Kind) -> wgpu::ComputePipeline {
        if let Some((_, p)) = self.built.iter().find(|(k, _)| *k == kind) {
            return p.clone();
        }
        let entry = if kind.per_path {
            SHADERS[1].entry_point
        } else {
            SHADERS[0].entry_point
        };
        let p = kit::specialised(device, &self.module, &self.layout, entry, &kind.constants());
        self.built.push((kind, p.clone()));
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_constant_is_an_override_of_the_shader() {
        let module = naga::front::wgsl::parse_str(SHADERS[0].source).expect("the shader parses");
        let names: Vec<&str> = module
            .overrides
            .iter()
            .filter_map(|(_, o)| o.name.as_deref())
            .collect();
        let p = Params {
            dims: 3,
            ..bytemuck::Zeroable::zeroed()
        };
        let consts = Kind::of(&p, true).constants();
        assert_eq!(names.len(), consts.len(), "{names:?}");
        for (name, _) in consts {
            assert!(
                names.contains(&name),
                "{name} is not an override: {names:?}"
            );
        }
        assert_eq!(consts[0], ("DIMS", 3.0));
    }
}
