//! The GPU evaluator: `shaders/evaluate.wgsl` through wgpu, in f32 (MODEL.md §12).
//!
//! One context per run: the device, the pipeline and the scenario's buffers are made once;
//! the population, result and download buffers are made for the largest population seen
//! and reused every generation. Each [`Evaluator::evaluate`] writes the control points,
//! dispatches one workgroup per path (split into several dispatches when the population
//! exceeds what one storage binding may hold), copies the results to a mappable buffer,
//! waits with a timeout, and reads them back. wgpu is used only inside this module.

pub mod layout;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bytemuck::Zeroable;
use rayon::prelude::*;
use wgpu::util::DeviceExt;

use crate::cpu::Context;
use crate::evaluate::{EvalError, Evaluation, Evaluator, Failure, check_buffer};
use crate::field::CurrentSource;
use crate::scenario::Scenario;
use layout::{PathResult, WORKGROUP_SIZE};

/// A WGSL stage: its file, entry point and workgroup size.
pub struct ShaderInfo {
    pub name: &'static str,
    pub source: &'static str,
    pub entry_point: &'static str,
    pub workgroup_size: u32,
}

/// Every shader of the crate, validated by a test with naga (no GPU needed).
pub const SHADERS: &[ShaderInfo] = &[ShaderInfo {
    name: "evaluate.wgsl",
    source: include_str!("../../shaders/evaluate.wgsl"),
    entry_point: "evaluate",
    workgroup_size: WORKGROUP_SIZE,
}];

/// How long one generation may take before the device is presumed hung.
const TIMEOUT: Duration = Duration::from_secs(300);

/// Paths per dispatch are a multiple of this, so that every binding offset is a multiple
/// of 256 bytes (the largest `min_storage_buffer_offset_alignment` wgpu allows).
const PATH_ALIGN: usize = 64;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found (not even a software one such as lavapipe)")]
    NoAdapter,
    #[error("no hardware GPU adapter found")]
    NoHardwareAdapter,
    #[error("the adapter `{adapter}` refused a device: {message}")]
    RequestDevice { adapter: String, message: String },
    #[error("the adapter `{0}` cannot run compute shaders")]
    NoCompute(String),
    #[error("GPU error: {0}")]
    Device(String),
    #[error("the GPU device was lost: {0}")]
    Lost(String),
    #[error("the GPU did not finish within {0:?}")]
    Timeout(Duration),
    #[error(
        "a population of {paths} paths needs {bytes} bytes in one buffer; the adapter allows {limit}"
    )]
    TooLarge {
        paths: usize,
        bytes: u64,
        limit: u64,
    },
}

impl From<GpuError> for EvalError {
    fn from(e: GpuError) -> Self {
        EvalError::Backend {
            backend: "gpu",
            message: e.to_string(),
        }
    }
}

/// What `asdplan devices` shows of an adapter.
#[derive(Debug, Clone)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub hardware: bool,
}

fn is_hardware(t: wgpu::DeviceType) -> bool {
    matches!(
        t,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    )
}

fn preference(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    // Vulkan, Metal, DX12: the backends with compute shaders; GL would only add noise.
    desc.backends = wgpu::Backends::PRIMARY;
    wgpu::Instance::new(desc)
}

fn adapters(instance: &wgpu::Instance) -> Vec<wgpu::Adapter> {
    let mut list = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY));
    list.sort_by_key(|a| preference(a.get_info().device_type));
    list
}

/// Every adapter, best first, and the index `auto` would pick (a hardware one), if any.
pub fn list_adapters() -> (Vec<AdapterSummary>, Option<usize>) {
    let list: Vec<AdapterSummary> = adapters(&instance())
        .iter()
        .map(|a| {
            let i = a.get_info();
            AdapterSummary {
                name: i.name.clone(),
                backend: format!("{:?}", i.backend),
                device_type: format!("{:?}", i.device_type),
                hardware: is_hardware(i.device_type),
            }
        })
        .collect();
    let auto = list.iter().position(|a| a.hardware);
    (list, auto)
}

/// Which adapters [`GpuEvaluator::new`] may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Any adapter, software ones (lavapipe) included: `--backend gpu`, and the tests.
    Any,
    /// Hardware only: `--backend auto`.
    Hardware,
}

struct DispatchChunk {
    bind_group: wgpu::BindGroup,
    paths: usize,
}

/// The f32 GPU evaluator.
pub struct GpuEvaluator {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    bind_layout: wgpu::BindGroupLayout,
    params: layout::Params,
    params_buf: wgpu::Buffer,
    vortex_buf: wgpu::Buffer,
    obstacle_buf: wgpu::Buffer,
    first_buf: wgpu::Buffer,
    weights_buf: wgpu::Buffer,
    trace_dummy: wgpu::Buffer,
    /// Population buffers, sized for `capacity` paths. The control points are written into
    /// `upload_buf` (mapped, host-visible) and copied to `cps_buf` on the device, so that no
    /// generation allocates staging memory.
    upload_buf: Option<wgpu::Buffer>,
    upload_mapped: bool,
    cps_buf: Option<wgpu::Buffer>,
    results_buf: Option<wgpu::Buffer>,
    download_buf: Option<wgpu::Buffer>,
    capacity: usize,
    /// Bind groups for the last population size seen.
    chunks: Vec<DispatchChunk>,
    chunks_for: usize,
    max_paths_per_dispatch: usize,
    max_buffer_size: u64,
    max_workgroups: u32,
    start: [f64; 2],
    m: usize,
    adapter: wgpu::AdapterInfo,
    /// Submit-to-done seconds of the last `run`.
    device_s: f64,
    lost: Arc<Mutex<Option<String>>>,
    failed: Arc<AtomicBool>,
}

impl GpuEvaluator {
    /// Opens an adapter and uploads the scenario.
    pub fn new(scenario: &Scenario, choice: AdapterChoice) -> Result<GpuEvaluator, GpuError> {
        GpuEvaluator::with_context(&scenario.current, &Context::new(scenario), choice)
    }

    /// Opens an adapter and uploads the current `source` and the evaluation context `ctx`
    /// (the one a CPU fallback then evaluates).
    pub fn with_context(
        source: &CurrentSource,
        ctx: &Context,
        choice: AdapterChoice,
    ) -> Result<GpuEvaluator, GpuError> {
        let instance = instance();
        let adapter = adapters(&instance)
            .into_iter()
            .find(|a| choice == AdapterChoice::Any || is_hardware(a.get_info().device_type))
            .ok_or(match choice {
                AdapterChoice::Any => GpuError::NoAdapter,
                AdapterChoice::Hardware => GpuError::NoHardwareAdapter,
            })?;
        let info = adapter.get_info();
        if !adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
        {
            return Err(GpuError::NoCompute(info.name));
        }
        // The adapter's own limits: large populations want its largest bindings.
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("asdplan"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::RequestDevice {
            adapter: info.name.clone(),
            message: e.to_string(),
        })?;
        let lost = Arc::new(Mutex::new(None));
        let lost_cb = lost.clone();
        device.set_device_lost_callback(move |reason, msg| {
            *lost_cb.lock().unwrap_or_else(|e| e.into_inner()) = Some(format!("{reason:?}: {msg}"));
        });
        let failed = Arc::new(AtomicBool::new(false));
        let failed_cb = failed.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            eprintln!("asdplan: GPU error: {e}");
            failed_cb.store(true, Ordering::SeqCst);
        }));

        let s = ctx.start;
        let rel = |p: [f64; 2]| [(p[0] - s[0]) as f32, (p[1] - s[1]) as f32];
        let params = layout::Params {
            n_points: ctx.table.samples() as u32,
            n_segments: (ctx.table.samples() - 1) as u32,
            m: ctx.m as u32,
            degree: ctx.table.degree as u32,
            n_vortices: source.vortices.len() as u32,
            n_obstacles: ctx.discs.len() as u32,
            debug: 0,
            _pad0: 0,
            speed2: (ctx.speed_mps * ctx.speed_mps) as f32,
            cell_size_m: ctx.domain.cell_size_m as f32,
            _pad1: 0.0,
            _pad2: 0.0,
            goal: rel(ctx.goal),
            domain_lo: rel([0.0, 0.0]),
            domain_hi: rel([ctx.domain.width, ctx.domain.height]),
            background: source.background_mps.map(|x| x as f32),
        };
        let mut vortices: Vec<layout::Vortex> = source
            .vortices
            .iter()
            .map(|v| {
                let c = rel(v.center);
                let z2 = v.radius * v.radius;
                layout::Vortex {
                    cx: c[0],
                    cy: c[1],
                    a: (v.strength / (2.0 * std::f64::consts::PI)) as f32,
                    inv_z2: (1.0 / z2) as f32,
                }
            })
            .collect();
        let mut obstacles: Vec<layout::Obstacle> = ctx
            .discs
            .iter()
            .map(|o| {
                let c = rel(o.center);
                layout::Obstacle {
                    cx: c[0],
                    cy: c[1],
                    vx: o.velocity[0] as f32,
                    vy: o.velocity[1] as f32,
                    r0: o.radius0 as f32,
                    growth: o.growth as f32,
                    _pad: [0.0; 2],
                }
            })
            .collect();
        // Storage bindings may not be empty; the counts in `params` keep the shader off these.
        if vortices.is_empty() {
            vortices.push(layout::Vortex::zeroed());
        }
        if obstacles.is_empty() {
            obstacles.push(layout::Obstacle::zeroed());
        }
        let weights: Vec<f32> = ctx.table.weights.iter().map(|&w| w as f32).collect();
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        use wgpu::BufferUsages as U;
        let params_buf = init(
            "params",
            bytemuck::bytes_of(&params),
            U::UNIFORM | U::COPY_DST,
        );
        let vortex_buf = init("vortices", bytemuck::cast_slice(&vortices), U::STORAGE);
        let obstacle_buf = init("obstacles", bytemuck::cast_slice(&obstacles), U::STORAGE);
        let first_buf = init(
            "spline_first",
            bytemuck::cast_slice(&ctx.table.first),
            U::STORAGE,
        );
        let weights_buf = init("spline_weights", bytemuck::cast_slice(&weights), U::STORAGE);
        let trace_dummy = init("trace (unused)", &[0u8; 16], U::STORAGE);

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
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("evaluate"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("evaluate"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(SHADERS[0].entry_point),
            compilation_options: Default::default(),
            cache: None,
        });
        let bytes_per_path = (ctx.m * 8).max(8) as u64;
        let by_binding = (limits.max_storage_buffer_binding_size / bytes_per_path) as usize;
        let max_paths_per_dispatch = (by_binding / PATH_ALIGN).max(1) * PATH_ALIGN;
        let ev = GpuEvaluator {
            device,
            queue,
            pipeline,
            bind_layout,
            params,
            params_buf,
            vortex_buf,
            obstacle_buf,
            first_buf,
            weights_buf,
            trace_dummy,
            cps_buf: None,
            results_buf: None,
            download_buf: None,
            upload_buf: None,
            upload_mapped: false,
            capacity: 0,
            chunks: Vec::new(),
            chunks_for: 0,
            max_paths_per_dispatch,
            max_buffer_size: limits.max_buffer_size,
            max_workgroups: limits.max_compute_workgroups_per_dimension,
            start: s,
            m: ctx.m,
            adapter: info,
            device_s: 0.0,
            lost,
            failed,
        };
        ev.check_health()?;
        Ok(ev)
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.adapter
    }

    /// `"NVIDIA H100 (Vulkan)"`.
    pub fn adapter_label(&self) -> String {
        format!("{} ({:?})", self.adapter.name, self.adapter.backend)
    }

    /// Caps the paths per dispatch (rounded up to a multiple of 64), so that tests can make a
    /// small population take several dispatches.
    pub fn with_max_paths_per_dispatch(mut self, paths: usize) -> GpuEvaluator {
        let p = paths.div_ceil(PATH_ALIGN).max(1) * PATH_ALIGN;
        self.max_paths_per_dispatch = self.max_paths_per_dispatch.min(p);
        self.chunks.clear();
        self.chunks_for = 0;
        self
    }

    /// Caps the workgroups per grid dimension, so that tests can exercise the 2-D grid a
    /// population above 65,535 paths takes, with a small population.
    pub fn with_max_workgroups_per_dimension(mut self, n: u32) -> GpuEvaluator {
        self.max_workgroups = self.max_workgroups.min(n.max(1));
        self
    }

    /// Dispatches needed for `paths` paths.
    pub fn dispatches_for(&self, paths: usize) -> usize {
        paths.div_ceil(self.max_paths_per_dispatch)
    }

    fn check_health(&self) -> Result<(), GpuError> {
        if let Some(msg) = self.lost.lock().unwrap_or_else(|e| e.into_inner()).clone() {
            return Err(GpuError::Lost(msg));
        }
        if self.failed.load(Ordering::SeqCst) {
            return Err(GpuError::Device("an earlier GPU operation failed".into()));
        }
        Ok(())
    }

    /// Grows the population buffers to hold `paths` paths; they are never shrunk.
    fn ensure_capacity(&mut self, paths: usize) -> Result<(), GpuError> {
        if paths <= self.capacity && self.cps_buf.is_some() {
            return Ok(());
        }
        let cap = paths.div_ceil(PATH_ALIGN) * PATH_ALIGN;
        let cps_bytes = (cap * self.m.max(1) * 8) as u64;
        let res_bytes = (cap * std::mem::size_of::<PathResult>()) as u64;
        if cps_bytes > self.max_buffer_size {
            return Err(GpuError::TooLarge {
                paths,
                bytes: cps_bytes,
                limit: self.max_buffer_size,
            });
        }
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        use wgpu::BufferUsages as U;
        let make = |label, size, usage| {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let upload = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("upload"),
            size: cps_bytes,
            usage: U::MAP_WRITE | U::COPY_SRC,
            mapped_at_creation: true,
        });
        let cps = make("control_points", cps_bytes, U::STORAGE | U::COPY_DST);
        let results = make("results", res_bytes, U::STORAGE | U::COPY_SRC);
        // MAP_READ pairs only with COPY_DST, hence a separate download buffer.
        let download = make("download", res_bytes, U::MAP_READ | U::COPY_DST);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(format!(
                "cannot allocate buffers for {paths} paths: {e}"
            )));
        }
        self.upload_buf = Some(upload);
        self.upload_mapped = true;
        self.cps_buf = Some(cps);
        self.results_buf = Some(results);
        self.download_buf = Some(download);
        self.capacity = cap;
        self.chunks.clear();
        self.chunks_for = 0;
        Ok(())
    }

    /// Bind groups covering `paths` paths, one per dispatch.
    fn prepare_chunks(&mut self, paths: usize, trace: Option<&wgpu::Buffer>) {
        if self.chunks_for == paths && trace.is_none() && !self.chunks.is_empty() {
            return;
        }
        let cps = self.cps_buf.as_ref().expect("capacity ensured");
        let results = self.results_buf.as_ref().expect("capacity ensured");
        let m = self.m as u64;
        self.chunks.clear();
        let mut first = 0;
        while first < paths {
            let n = (paths - first).min(self.max_paths_per_dispatch);
            let range = |buf, stride| slice_binding(buf, first as u64 * stride, n as u64 * stride);
            let whole = wgpu::Buffer::as_entire_binding;
            // In binding order: 0 params, 1 vortices, 2 obstacles, 3-4 spline table, 5 control
            // points, 6 results, 7 trace.
            let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("evaluate"),
                layout: &self.bind_layout,
                entries: &[
                    whole(&self.params_buf),
                    whole(&self.vortex_buf),
                    whole(&self.obstacle_buf),
                    whole(&self.first_buf),
                    whole(&self.weights_buf),
                    range(cps, m.max(1) * 8),
                    range(results, 8),
                    whole(trace.unwrap_or(&self.trace_dummy)),
                ]
                .into_iter()
                .enumerate()
                .map(|(binding, resource)| wgpu::BindGroupEntry {
                    binding: binding as u32,
                    resource,
                })
                .collect::<Vec<_>>(),
            });
            self.chunks.push(DispatchChunk {
                bind_group,
                paths: n,
            });
            first += n;
        }
        self.chunks_for = if trace.is_some() { 0 } else { paths };
    }

    /// Writes the control points of `cps.len() / 2m` paths, relative to S and in f32, into
    /// the upload buffer (mapping it again if the last generation unmapped it), converting
    /// in parallel straight into the mapped memory.
    fn upload(&mut self, cps: &[f64]) -> Result<(), GpuError> {
        let paths = cps.len() / (2 * self.m.max(1));
        self.check_health()?;
        self.ensure_capacity(paths.max(1))?;
        let upload = self.upload_buf.as_ref().expect("capacity ensured");
        if !self.upload_mapped {
            let (tx, rx) = std::sync::mpsc::channel();
            upload.map_async(wgpu::MapMode::Write, .., move |r| {
                let _ = tx.send(r);
            });
            self.wait("mapping the upload buffer", rx)?;
            self.upload_mapped = true;
        }
        let bytes = (cps.len() * 4) as u64;
        if bytes > 0 {
            let mut view = upload
                .get_mapped_range_mut(..bytes)
                .map_err(|e| GpuError::Device(e.to_string()))?;
            write_relative(view.slice(..), cps, self.start);
        }
        upload.unmap();
        self.upload_mapped = false;
        Ok(())
    }

    /// Polls until the device is idle, then takes the map callback's answer from `rx`.
    fn wait(
        &self,
        what: &str,
        rx: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    ) -> Result<(), GpuError> {
        let polled = self.device.poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: Some(TIMEOUT),
        });
        if let Err(e) = polled {
            self.check_health()?;
            return Err(match e {
                wgpu::PollError::Timeout => GpuError::Timeout(TIMEOUT),
                other => GpuError::Device(other.to_string()),
            });
        }
        match rx.recv_timeout(Duration::from_secs(1)) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(GpuError::Device(format!("{what}: {e}"))),
            Err(_) => Err(GpuError::Timeout(TIMEOUT)),
        }
    }

    /// Runs the shader over the `paths` paths [`GpuEvaluator::upload`] wrote, and hands
    /// their results, still in the mapped download buffer, to `read`.
    fn run(
        &mut self,
        paths: usize,
        trace: Option<&wgpu::Buffer>,
        read: impl FnOnce(&[PathResult]),
    ) -> Result<(), GpuError> {
        self.check_health()?;
        self.ensure_capacity(paths)?;
        self.prepare_chunks(paths, trace);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let upload = self.upload_buf.as_ref().expect("capacity ensured");
        let cps = self.cps_buf.as_ref().expect("capacity ensured");
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("evaluate"),
            });
        let cps_bytes = (paths * self.m * 8) as u64;
        if cps_bytes > 0 {
            encoder.copy_buffer_to_buffer(upload, 0, cps, 0, cps_bytes);
        }
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("evaluate"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            for chunk in &self.chunks {
                // One workgroup per path on a 2-D grid: x holds at most max_workgroups.
                let x = (chunk.paths as u32).min(self.max_workgroups);
                let y = (chunk.paths as u32).div_ceil(x);
                pass.set_bind_group(0, &chunk.bind_group, &[]);
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        let bytes = (paths * std::mem::size_of::<PathResult>()) as u64;
        let results = self.results_buf.as_ref().expect("capacity ensured");
        let download = self.download_buf.as_ref().expect("capacity ensured");
        encoder.copy_buffer_to_buffer(results, 0, download, 0, bytes);
        let submitted = Instant::now();
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        download.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
            let _ = tx.send(r);
        });
        let waited = self.wait("reading results back", rx);
        self.device_s = submitted.elapsed().as_secs_f64();
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(e.to_string()));
        }
        waited?;
        {
            let view = download
                .get_mapped_range(..bytes)
                .map_err(|e| GpuError::Device(e.to_string()))?;
            read(bytemuck::cast_slice::<u8, PathResult>(&view));
        }
        download.unmap();
        self.check_health()
    }

    /// Path points (cells, absolute) and arrival times of one path, as the shader computed
    /// them: the stage-by-stage view the parity tests compare with the CPU.
    pub fn trace(&mut self, cps: &[f64]) -> Result<(Vec<[f64; 2]>, Vec<f64>), EvalError> {
        check_buffer(cps, 1, self.m)?;
        self.upload(cps)?;
        let n_points = self.params.n_points as u64;
        let trace = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("trace"),
            size: n_points * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let download = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("trace download"),
            size: n_points * 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut p = self.params;
        p.debug = 1;
        self.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&p));
        let ran = self.run(1, Some(&trace), |_| {});
        self.queue
            .write_buffer(&self.params_buf, 0, bytemuck::bytes_of(&self.params));
        self.chunks.clear();
        self.chunks_for = 0;
        ran?;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&trace, 0, &download, 0, n_points * 16);
        self.queue.submit([encoder.finish()]);
        download.map_async(wgpu::MapMode::Read, .., |_| {});
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(TIMEOUT),
            })
            .map_err(|e| GpuError::Device(e.to_string()))?;
        let view = download
            .get_mapped_range(..)
            .map_err(|e| GpuError::Device(e.to_string()))?;
        let raw: &[[f32; 4]] = bytemuck::cast_slice(&view);
        let points = raw
            .iter()
            .map(|q| [q[0] as f64 + self.start[0], q[1] as f64 + self.start[1]])
            .collect();
        let times = raw.iter().map(|q| q[2] as f64).collect();
        Ok((points, times))
    }
}

impl Evaluator for GpuEvaluator {
    fn describe(&self) -> String {
        format!("gpu {}", self.adapter_label())
    }

    fn backend(&self) -> &'static str {
        "gpu"
    }

    fn adapter(&self) -> Option<String> {
        Some(self.adapter_label())
    }

    fn control_points(&self) -> usize {
        self.m
    }

    fn last_device_s(&self) -> Option<f64> {
        Some(self.device_s)
    }

    fn evaluate(&mut self, cps: &[f64], out: &mut [Evaluation]) -> Result<(), EvalError> {
        check_buffer(cps, out.len(), self.m)?;
        if out.is_empty() {
            return Ok(());
        }
        self.upload(cps)?;
        self.run(out.len(), None, |results| {
            out.par_iter_mut()
                .zip(results.par_iter())
                .with_min_len(4096)
                .for_each(|(e, r)| *e = to_evaluation(r));
        })?;
        Ok(())
    }
}

/// Coordinates per leaf of the parallel conversion: a leaf's f32 copy (16 KiB) stays in L1
/// before it goes to the mapped memory in one copy.
const LEAF: usize = 4096;

/// `dst[i] = (cps[i] - start[i % 2]) as f32`, leaf by leaf over the rayon pool.
fn write_relative(dst: wgpu::WriteOnly<'_, [u8]>, cps: &[f64], start: [f64; 2]) {
    let (leaves, rest) = dst.into_chunks::<{ LEAF * 4 }>();
    // Sized leaves are `Send`; the slice of them is not, hence the Vec (one per generation).
    let leaves: Vec<wgpu::WriteOnly<'_, [u8; LEAF * 4]>> = leaves.into_iter().collect();
    let (full, tail) = cps.split_at(leaves.len() * LEAF);
    leaves
        .into_par_iter()
        .zip(full.par_chunks(LEAF))
        .for_each(|(d, c)| write_leaf(d.into(), c, start));
    write_leaf(rest, tail, start);
}

fn write_leaf(mut dst: wgpu::WriteOnly<'_, [u8]>, cps: &[f64], start: [f64; 2]) {
    let mut leaf = [0f32; LEAF];
    for (q, p) in leaf.chunks_exact_mut(2).zip(cps.chunks_exact(2)) {
        q[0] = (p[0] - start[0]) as f32;
        q[1] = (p[1] - start[1]) as f32;
    }
    dst.copy_from_slice(bytemuck::cast_slice(&leaf[..cps.len()]));
}

fn slice_binding(buf: &wgpu::Buffer, offset: u64, size: u64) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer: buf,
        offset,
        size: wgpu::BufferSize::new(size),
    })
}

/// The shader's flags in MODEL.md §14 order.
fn to_evaluation(r: &PathResult) -> Evaluation {
    let t = r.travel_time_s as f64;
    let failure = if r.flags & layout::INFEASIBLE != 0 {
        Some(Failure::CurrentTooStrong)
    } else if r.flags & layout::OUT_OF_DOMAIN != 0 {
        Some(Failure::OutOfDomain)
    } else if r.flags & layout::COLLISION != 0 {
        Some(Failure::Collision)
    } else {
        None
    };
    Evaluation {
        cost_s: if failure.is_none() { t } else { f64::INFINITY },
        travel_time_s: (failure != Some(Failure::CurrentTooStrong)).then_some(t),
        failure,
    }
}

/// Whether GPU tests must fail rather than skip when no adapter exists.
pub fn gpu_required() -> bool {
    std::env::var("ASDPLAN_REQUIRE_GPU").is_ok_and(|v| v == "1")
}
