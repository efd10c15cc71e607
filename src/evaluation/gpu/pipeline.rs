//! The compute pipeline: `shaders/evaluate.wgsl` compiled once per device, with the bind
//! group layout its ten bindings need (see the shader's header for their roles).

use super::SHADERS;

pub struct Pipeline {
    /// `evaluate`: a workgroup per path.
    pub pipeline: wgpu::ComputePipeline,
    /// `evaluate_walk`: an invocation per path, for time-varying grids.
    pub walk: wgpu::ComputePipeline,
    pub bind_layout: wgpu::BindGroupLayout,
}

impl Pipeline {
    pub fn new(device: &wgpu::Device) -> Pipeline {
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some(SHADERS[0].name),
            source: wgpu::ShaderSource::Wgsl(SHADERS[0].source.into()),
        };
        // SAFETY: every loop of the shader is bounded by a count in `params` (segments,
        // spline weights, vortices, obstacles, scan steps), so the loop counters naga adds
        // to guard against infinite loops only cost instructions in the vortex sum; buffer
        // bounds checks stay on.
        let module = unsafe {
            device.create_shader_module_trusted(
                desc,
                wgpu::ShaderRuntimeChecks {
                    bounds_checks: true,
                    force_loop_bounding: false,
                    ..wgpu::ShaderRuntimeChecks::checked()
                },
            )
        };
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        };
        let storage = |read_only| wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        // 0 params (uniform); 1 vortices, 2 obstacles, 3-4 spline table, 5 control points
        // (read-only storage); 6 results, 7 trace (read-write storage); 8 grid (read-only); 9
        // the segment window (uniform, a dynamic offset per dispatch).
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("evaluate"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                ),
                entry(1, storage(true)),
                entry(2, storage(true)),
                entry(3, storage(true)),
                entry(4, storage(true)),
                entry(5, storage(true)),
                entry(6, storage(false)),
                entry(7, storage(false)),
                entry(8, storage(true)),
                entry(
                    9,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(16),
                    },
                ),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("evaluate"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Pipeline {
            pipeline: make(SHADERS[0].entry_point),
            walk: make(SHADERS[1].entry_point),
            bind_layout,
        }
    }
}
