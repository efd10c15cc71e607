//! The level set's stepper on a GPU: `shaders/levelset.wgsl` through wgpu, in f32.
//!
//! Everything is made once: the pipelines, the problem's buffers (the current at every node
//! and frame, the forbidden distance, the obstacles), the three front buffers, the stage
//! records and the snapshot and download buffers. A chunk of steps is one submission: for
//! every step one compute pass of four dispatches (the three stages and `deepen`, each
//! with its own `Stage` record at a dynamic offset), then a copy of the front into that
//! step's snapshot slot; at the end the slots are copied down and handed to the driver,
//! which watches the goal exactly as it does for the CPU.

use std::sync::mpsc;
use std::time::Duration;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::problem::Problem;
use super::stencil::{BAND_NODES, DEEPEN_SLOPE, Stage};
use super::{LevelSetError, Stepper};
use crate::evaluation::gpu::GpuError;
use crate::evaluation::gpu::adapter::{self, AdapterChoice, Health};

/// The shader, for the naga validation test and the pipelines.
pub const SOURCE: &str = include_str!("../../../shaders/levelset.wgsl");
pub const WORKGROUP: u32 = 16;

/// How long one chunk may take before the device is presumed hung.
const TIMEOUT: Duration = Duration::from_secs(300);

/// The most steps one submission holds, and the most bytes their snapshots may take.
const MAX_CHUNK: usize = 32;
const MAX_SNAPSHOT_BYTES: usize = 64 << 20;

/// Which adapters the stepper may use (as the evaluator's `AdapterChoice`).
pub use crate::evaluation::gpu::AdapterChoice as Adapters;

/// The WGSL `Stage` record, padded to the uniform buffer's offset alignment by the host.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct StageRecord {
    pub a: f32,
    pub b: f32,
    pub dt: f32,
    pub w: f32,
    pub fa: u32,
    pub fb: u32,
    pub nx: u32,
    pub ny: u32,
    pub hx: f32,
    pub hy: f32,
    pub speed: f32,
    pub band: f32,
    pub t_keep: f32,
    pub n_obstacles: u32,
    pub deepen_slope: f32,
    pub nodes: u32,
}

impl StageRecord {
    /// The record of stage `s` on problem `p` (the frame bracket taken in f64, as the CPU).
    pub fn new(p: &Problem, s: &Stage) -> StageRecord {
        let (fa, fb, w) = p.bracket(s.t_rate);
        let l = p.lattice;
        StageRecord {
            a: s.a as f32,
            b: s.b as f32,
            dt: s.dt as f32,
            w: w as f32,
            fa: fa as u32,
            fb: fb as u32,
            nx: l.nx as u32,
            ny: l.ny as u32,
            hx: l.h[0] as f32,
            hy: l.h[1] as f32,
            speed: p.speed as f32,
            band: (BAND_NODES * l.h[0].max(l.h[1])) as f32,
            t_keep: s.t_keep as f32,
            n_obstacles: p.obstacles.len() as u32,
            deepen_slope: DEEPEN_SLOPE as f32,
            nodes: l.nodes() as u32,
        }
    }
}

/// The obstacles as the shader reads them: `(cx, cy, vx, vy), (r0, growth, 0, 0)`.
fn obstacle_table(p: &Problem) -> Vec<[f32; 4]> {
    let mut t: Vec<[f32; 4]> = p
        .obstacles
        .iter()
        .flat_map(|o| {
            [
                [
                    o.center[0] as f32,
                    o.center[1] as f32,
                    o.velocity[0] as f32,
                    o.velocity[1] as f32,
                ],
                [o.radius0 as f32, o.growth as f32, 0.0, 0.0],
            ]
        })
        .collect();
    // A binding is never empty.
    if t.is_empty() {
        t.push([0.0; 4]);
    }
    t
}

fn f32s(x: &[f64]) -> Vec<f32> {
    x.iter().map(|&v| v as f32).collect()
}

pub struct GpuStepper<'a> {
    problem: &'a Problem,
    device: wgpu::Device,
    queue: wgpu::Queue,
    health: Health,
    info: wgpu::AdapterInfo,
    stage: wgpu::ComputePipeline,
    deepen: wgpu::ComputePipeline,
    /// One bind group per pass of a step: stage 1, 2, 3, deepen.
    groups: [wgpu::BindGroup; 4],
    records: wgpu::Buffer,
    /// Bytes between two stage records: the adapter's uniform offset alignment.
    stride: u64,
    phi: wgpu::Buffer,
    snapshots: wgpu::Buffer,
    download: wgpu::Buffer,
    chunk: usize,
    /// The front after each step of the last chunk, in f64 for the driver.
    scratch: Vec<f64>,
    /// The last chunk's fronts as read back (f32), kept between chunks.
    fronts: Vec<f32>,
}

impl<'a> GpuStepper<'a> {
    /// A stepper for `p` from the first front `phi0`, on the best adapter `choice` allows.
    pub fn new(p: &'a Problem, phi0: &[f64], choice: AdapterChoice) -> Result<Self, GpuError> {
        let opened = adapter::open(choice)?;
        let device = opened.device;
        let n = p.lattice.nodes();
        let bytes = (n * 4) as u64;
        let limit = opened.limits.max_storage_buffer_binding_size;
        let table = (p.cu.len() * 4) as u64;
        if table > limit || bytes > limit {
            return Err(GpuError::Device(format!(
                "the level set's current table needs {} bytes in one buffer; the adapter allows {limit}",
                table.max(bytes)
            )));
        }
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("levelset.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
        });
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
        let record_size = std::mem::size_of::<StageRecord>() as u64;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("levelset"),
            entries: &[
                entry(
                    0,
                    wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(record_size),
                    },
                ),
                entry(1, storage(true)),
                entry(2, storage(true)),
                entry(3, storage(false)),
                entry(4, storage(true)),
                entry(5, storage(true)),
                entry(6, storage(true)),
                entry(7, storage(true)),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("levelset"),
            bind_group_layouts: &[Some(&layout)],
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
        let (stage, deepen) = (make("stage"), make("deepen"));
        use wgpu::BufferUsages as U;
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let phi0 = f32s(phi0);
        let front = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let phi = init("phi", bytemuck::cast_slice(&phi0), front);
        let s1 = init("s1", bytemuck::cast_slice(&phi0), front);
        let s2 = init("s2", bytemuck::cast_slice(&phi0), front);
        let cu = init("cu", bytemuck::cast_slice(&f32s(&p.cu)), U::STORAGE);
        let cv = init("cv", bytemuck::cast_slice(&f32s(&p.cv)), U::STORAGE);
        let forbidden = init(
            "forbidden",
            bytemuck::cast_slice(&f32s(&p.forbidden)),
            U::STORAGE,
        );
        let obstacles = init(
            "obstacles",
            bytemuck::cast_slice(&obstacle_table(p)),
            U::STORAGE,
        );
        let chunk = (MAX_SNAPSHOT_BYTES / (n * 4)).clamp(1, MAX_CHUNK);
        let align = opened.limits.min_uniform_buffer_offset_alignment as u64;
        let stride = record_size.div_ceil(align) * align;
        let records = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("stages"),
            size: stride * 4 * chunk as u64,
            usage: U::UNIFORM | U::COPY_DST,
            mapped_at_creation: false,
        });
        let snapshots = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("snapshots"),
            size: bytes * chunk as u64,
            usage: U::COPY_DST | U::COPY_SRC,
            mapped_at_creation: false,
        });
        let download = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("download"),
            size: bytes * chunk as u64,
            usage: U::COPY_DST | U::MAP_READ,
            mapped_at_creation: false,
        });
        let group = |n_in: &wgpu::Buffer, s_in: &wgpu::Buffer, out: &wgpu::Buffer| {
            let whole = wgpu::Buffer::as_entire_binding;
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("levelset"),
                layout: &layout,
                entries: &[
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &records,
                        offset: 0,
                        size: wgpu::BufferSize::new(record_size),
                    }),
                    whole(n_in),
                    whole(s_in),
                    whole(out),
                    whole(&cu),
                    whole(&cv),
                    whole(&forbidden),
                    whole(&obstacles),
                ]
                .into_iter()
                .enumerate()
                .map(|(i, resource)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource,
                })
                .collect::<Vec<_>>(),
            })
        };
        // As the CPU's `CpuFront::step`: s1 = L(phi, phi), s2 = L(phi, s1), s1 = L(phi, s2),
        // then phi = deepen(s1) (its phi_s binding unused).
        let groups = [
            group(&phi, &phi, &s1),
            group(&phi, &s1, &s2),
            group(&phi, &s2, &s1),
            group(&s1, &s2, &phi),
        ];
        Ok(GpuStepper {
            problem: p,
            device,
            queue: opened.queue,
            health: opened.health,
            info: opened.info,
            stage,
            deepen,
            groups,
            records,
            stride,
            phi,
            snapshots,
            download,
            chunk,
            scratch: vec![0.0; n],
            fronts: Vec::with_capacity(chunk * n),
        })
    }

    /// Runs `count <= chunk` steps from `t` in one submission; their fronts are then in the
    /// mapped download buffer, handed to `read`.
    fn submit(
        &mut self,
        t: f64,
        dt: f64,
        count: usize,
        read: &mut dyn FnMut(&[f32]),
    ) -> Result<(), GpuError> {
        self.health.check()?;
        let p = self.problem;
        let l = p.lattice;
        let mut bytes = vec![0u8; self.stride as usize * 4 * count];
        for s in 0..count {
            let stages = Stage::of_step(t + s as f64 * dt, dt);
            let deepen = stages[2];
            for (q, st) in stages.iter().chain(std::iter::once(&deepen)).enumerate() {
                let at = (4 * s + q) * self.stride as usize;
                let r = StageRecord::new(p, st);
                bytes[at..at + std::mem::size_of::<StageRecord>()]
                    .copy_from_slice(bytemuck::bytes_of(&r));
            }
        }
        self.queue.write_buffer(&self.records, 0, &bytes);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("levelset"),
            });
        let gx = (l.nx as u32).div_ceil(WORKGROUP);
        let gy = (l.ny as u32).div_ceil(WORKGROUP);
        let node_bytes = (l.nodes() * 4) as u64;
        for s in 0..count {
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("step"),
                    timestamp_writes: None,
                });
                for (q, g) in self.groups.iter().enumerate() {
                    pass.set_pipeline(if q < 3 { &self.stage } else { &self.deepen });
                    let offset = ((4 * s + q) as u64 * self.stride) as u32;
                    pass.set_bind_group(0, g, &[offset]);
                    pass.dispatch_workgroups(gx, gy, 1);
                }
            }
            encoder.copy_buffer_to_buffer(
                &self.phi,
                0,
                &self.snapshots,
                s as u64 * node_bytes,
                node_bytes,
            );
        }
        let used = count as u64 * node_bytes;
        encoder.copy_buffer_to_buffer(&self.snapshots, 0, &self.download, 0, used);
        self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        self.download
            .slice(..used)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        let waited = adapter::wait_for_map(
            &self.device,
            &self.health,
            "reading the front back",
            TIMEOUT,
            rx,
        );
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device(e.to_string()));
        }
        waited?;
        {
            let view = self
                .download
                .get_mapped_range(..used)
                .map_err(|e| GpuError::Device(e.to_string()))?;
            read(bytemuck::cast_slice::<u8, f32>(&view));
        }
        self.download.unmap();
        self.health.check()
    }
}

impl Stepper for GpuStepper<'_> {
    fn advance(
        &mut self,
        t: f64,
        dt: f64,
        count: usize,
        sink: &mut dyn FnMut(f64, &[f64]) -> bool,
    ) -> Result<(), LevelSetError> {
        let n = self.problem.lattice.nodes();
        let mut done = 0;
        while done < count {
            let k = (count - done).min(self.chunk);
            let t_chunk = t + done as f64 * dt;
            // The read-back buffer is reused: taken out while `submit` borrows `self`.
            let mut fronts = std::mem::take(&mut self.fronts);
            fronts.clear();
            let submitted = self.submit(t_chunk, dt, k, &mut |f| fronts.extend_from_slice(f));
            let mut stop = false;
            if submitted.is_ok() {
                for s in 0..k {
                    for (x, &y) in self.scratch.iter_mut().zip(&fronts[s * n..(s + 1) * n]) {
                        *x = y as f64;
                    }
                    if !sink(t_chunk + (s + 1) as f64 * dt, &self.scratch) {
                        stop = true;
                        break;
                    }
                }
            }
            self.fronts = fronts;
            submitted?;
            if stop {
                return Ok(());
            }
            done += k;
        }
        Ok(())
    }

    fn describe(&self) -> String {
        format!("gpu (f32, {})", self.info.name)
    }
}
