//! The few wgpu calls both GPU programs make (the population evaluator and the level set's
//! stepper), each written once: a shader module, a bind-group layout from a list of binding
//! kinds, compute pipelines by entry point, a bind group from buffer ranges, buffers by role,
//! and a read-back that maps, waits with a timeout and unmaps. With [`super::adapter`]
//! (finding an adapter, opening a device, its health) this is the crate's one GPU layer:
//! nothing outside `evaluation::gpu` names wgpu.

use std::time::Duration;

use wgpu::util::DeviceExt;

use super::GpuError;
use super::adapter::{Health, wait_for_map};

/// A binding of a compute shader's group 0, in binding order.
#[derive(Debug, Clone, Copy)]
pub enum Binding {
    /// A uniform buffer; `dynamic` when each dispatch picks its record by a dynamic offset,
    /// `min_size` the record's size then.
    Uniform { dynamic: bool, min_size: u64 },
    /// A storage buffer.
    Storage { read_only: bool },
}

/// What a buffer is for, and so its usage flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A uniform the host rewrites (`queue.write_buffer`).
    Uniform,
    /// Read by the shader, written once or rewritten by the host.
    Input,
    /// Written by the shader, copied out.
    Output,
    /// Read and written by the shader, copied in and out.
    Work,
    /// Host-visible, written by the host, copied to the device.
    Upload,
    /// Host-visible, copied into from the device, read by the host.
    Download,
    /// Device-only copies (snapshots).
    Copies,
}

impl Role {
    fn usage(self) -> wgpu::BufferUsages {
        use wgpu::BufferUsages as U;
        match self {
            Role::Uniform => U::UNIFORM | U::COPY_DST,
            Role::Input => U::STORAGE | U::COPY_DST,
            Role::Output => U::STORAGE | U::COPY_SRC,
            Role::Work => U::STORAGE | U::COPY_SRC | U::COPY_DST,
            Role::Upload => U::MAP_WRITE | U::COPY_SRC,
            Role::Download => U::MAP_READ | U::COPY_DST,
            Role::Copies => U::COPY_SRC | U::COPY_DST,
        }
    }
}

/// A buffer holding `contents`.
pub fn buffer_init(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    role: Role,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: role.usage(),
    })
}

/// An empty buffer of `size` bytes (`mapped` at creation: an upload buffer's first write).
pub fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    role: Role,
    mapped: bool,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: role.usage(),
        mapped_at_creation: mapped,
    })
}

/// A WGSL module; `unbounded_loops` drops naga's loop counters (for a shader whose every
/// loop is bounded by a count it reads), keeping buffer bounds checks.
pub fn module(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    unbounded_loops: bool,
) -> wgpu::ShaderModule {
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    };
    if !unbounded_loops {
        return device.create_shader_module(desc);
    }
    // SAFETY: the caller's shader bounds every loop by a count in its uniforms, so the loop
    // counters naga adds to guard against infinite loops only cost instructions; buffer
    // bounds checks stay on.
    unsafe {
        device.create_shader_module_trusted(
            desc,
            wgpu::ShaderRuntimeChecks {
                bounds_checks: true,
                force_loop_bounding: false,
                ..wgpu::ShaderRuntimeChecks::checked()
            },
        )
    }
}

/// A bind-group layout of `bindings` (binding `i` is `bindings[i]`), for compute.
pub fn bind_layout(
    device: &wgpu::Device,
    label: &str,
    bindings: &[Binding],
) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: match *b {
                Binding::Uniform { dynamic, min_size } => wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: dynamic,
                    min_binding_size: wgpu::BufferSize::new(min_size),
                },
                Binding::Storage { read_only } => wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &entries,
    })
}

/// One compute pipeline per entry point of `module`, all over `layout`.
pub fn pipelines<const N: usize>(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    entries: [&str; N],
) -> [wgpu::ComputePipeline; N] {
    let pipeline_layout = pipeline_layout(device, layout);
    entries.map(|entry| specialised(device, module, &pipeline_layout, entry, &[]))
}

/// The pipeline layout of one bind group.
pub fn pipeline_layout(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
) -> wgpu::PipelineLayout {
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    })
}

/// The compute pipeline of `entry` with the shader's override `constants` set (by name).
pub fn specialised(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(layout),
        module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            ..Default::default()
        },
        cache: None,
    })
}

/// `size` bytes of `buffer` from `offset`, as a binding.
pub fn range(buffer: &wgpu::Buffer, offset: u64, size: u64) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset,
        size: wgpu::BufferSize::new(size),
    })
}

/// A bind group of `resources` (binding `i` is `resources[i]`) on `layout`.
pub fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: Vec<wgpu::BindingResource<'_>>,
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = resources
        .into_iter()
        .enumerate()
        .map(|(i, resource)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource,
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// Maps the first `bytes` of `download` (after the submission that fills it), waits at
/// most `timeout`, hands them to `read` and unmaps. A lost device, a timeout or a failed
/// map is an error naming `what`.
pub fn read_back(
    device: &wgpu::Device,
    health: &Health,
    download: &wgpu::Buffer,
    bytes: u64,
    what: &str,
    timeout: Duration,
    read: impl FnOnce(&[u8]),
) -> Result<(), GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    download.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
        let _ = tx.send(r);
    });
    wait_for_map(device, health, what, timeout, rx)?;
    {
        let view = download
            .get_mapped_range(..bytes)
            .map_err(|e| GpuError::Device(e.to_string()))?;
        read(&view);
    }
    download.unmap();
    Ok(())
}

/// Runs `f` inside a validation error scope: a validation error it caused is the error.
pub fn validated<T>(
    device: &wgpu::Device,
    f: impl FnOnce() -> Result<T, GpuError>,
) -> Result<T, GpuError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(GpuError::Device(e.to_string()));
    }
    out
}
