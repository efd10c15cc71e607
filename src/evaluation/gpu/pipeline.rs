//! The evaluator's pipelines: `shaders/evaluate.wgsl` compiled once per device, its two
//! entry points, and the bind-group layout its ten bindings need (see the shader's header
//! for their roles).

use super::SHADERS;
use super::kit::{self, Binding};

pub struct Pipeline {
    /// `evaluate`: a workgroup per path.
    pub pipeline: wgpu::ComputePipeline,
    /// `evaluate_walk`: an invocation per path.
    pub walk: wgpu::ComputePipeline,
    pub bind_layout: wgpu::BindGroupLayout,
}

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

impl Pipeline {
    pub fn new(device: &wgpu::Device) -> Pipeline {
        // Every loop of the shader is bounded by a count in `params` (segments, spline
        // weights, vortices, obstacles, scan steps, bisection lengths).
        let module = kit::module(device, SHADERS[0].name, SHADERS[0].source, true);
        let bind_layout = kit::bind_layout(device, "evaluate", &BINDINGS);
        let [pipeline, walk] = kit::pipelines(
            device,
            &module,
            &bind_layout,
            [SHADERS[0].entry_point, SHADERS[1].entry_point],
        );
        Pipeline {
            pipeline,
            walk,
            bind_layout,
        }
    }
}
