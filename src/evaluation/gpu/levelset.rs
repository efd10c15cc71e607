//! The level set's steps on the device (MODEL.md §18): `shaders/levelset.wgsl` over the
//! lattice tables `planning::levelset` builds, through this folder's one GPU layer (the
//! adapter, [`super::kit`]'s pipelines, buffers and read-back). It knows nothing of the
//! problem: the tables come as plain arrays and each step's three `Stage` records as bytes;
//! `planning::levelset::gpu` makes both and drives the steps.
//!
//! Everything is made once: the pipelines, the tables' buffers, the three front buffers,
//! the stage records and the snapshot and download buffers. A chunk of steps is one
//! submission: for every step one compute pass of three dispatches (the Runge-Kutta stages,
//! each with its own record at a dynamic offset), then copies of the new front into `phi`
//! and into that step's snapshot slot; at the end the slots are copied down and read back.

use std::time::Duration;

use super::GpuError;
use super::adapter::{self, AdapterChoice, Health};
use super::kit::{self, Binding, Role};

/// The shader, for the naga validation test and the pipelines.
pub const SOURCE: &str = include_str!("../../../shaders/levelset.wgsl");
/// Its workgroups are `WORKGROUP x WORKGROUP` nodes.
pub const WORKGROUP: u32 = 16;

/// How long one chunk may take before the device is presumed hung.
const TIMEOUT: Duration = Duration::from_secs(300);

/// The most steps one submission holds, and the most bytes their snapshots may take.
const MAX_CHUNK: usize = 32;
const MAX_SNAPSHOT_BYTES: usize = 64 << 20;

/// What the shader reads of a level-set problem, as plain arrays (f64 ones go to f32).
pub struct LevelSetTables<'a> {
    /// Lattice nodes along x and y.
    pub nx: usize,
    pub ny: usize,
    /// The first front, a value per node.
    pub phi0: &'a [f64],
    /// The current at every node and frame.
    pub cu: &'a [f64],
    pub cv: &'a [f64],
    /// The forbidden regions' signed distance per node.
    pub forbidden: &'a [f64],
    /// The obstacles, two `vec4<f32>` each (at least one entry: a binding is never empty).
    pub obstacles: &'a [[f32; 4]],
    /// Bytes of one `Stage` record.
    pub record_size: u64,
}

pub struct LevelSetDevice {
    device: wgpu::Device,
    queue: wgpu::Queue,
    health: Health,
    info: wgpu::AdapterInfo,
    stage: wgpu::ComputePipeline,
    /// One bind group per pass of a step: stage 1, 2, 3.
    groups: [wgpu::BindGroup; 3],
    records: wgpu::Buffer,
    /// Bytes between two stage records: the adapter's uniform offset alignment.
    stride: u64,
    phi: wgpu::Buffer,
    /// The third stage's output: the step's new front.
    s1: wgpu::Buffer,
    snapshots: wgpu::Buffer,
    download: wgpu::Buffer,
    chunk: usize,
    nx: usize,
    ny: usize,
}

fn f32s(x: &[f64]) -> Vec<f32> {
    x.iter().map(|&v| v as f32).collect()
}

impl LevelSetDevice {
    /// The device for `t`, on the best adapter `choice` allows.
    pub fn new(t: &LevelSetTables<'_>, choice: AdapterChoice) -> Result<Self, GpuError> {
        let opened = adapter::open(choice)?;
        let device = opened.device;
        let n = t.nx * t.ny;
        let bytes = (n * 4) as u64;
        let limit = opened.limits.max_storage_buffer_binding_size;
        let table = (t.cu.len() * 4) as u64;
        if table > limit || bytes > limit {
            return Err(GpuError::Device(format!(
                "the level set's current table needs {} bytes in one buffer; the adapter allows {limit}",
                table.max(bytes)
            )));
        }
        let module = kit::module(&device, "levelset.wgsl", SOURCE, false);
        let input = Binding::Storage { read_only: true };
        let layout = kit::bind_layout(
            &device,
            "levelset",
            &[
                Binding::Uniform {
                    dynamic: true,
                    min_size: t.record_size,
                },
                input,
                input,
                Binding::Storage { read_only: false },
                input,
                input,
                input,
                input,
            ],
        );
        let [stage] = kit::pipelines(&device, &module, &layout, ["stage"]);
        let init = |label, contents: &[u8], role| kit::buffer_init(&device, label, contents, role);
        let phi0 = f32s(t.phi0);
        let phi = init("phi", bytemuck::cast_slice(&phi0), Role::Work);
        let s1 = init("s1", bytemuck::cast_slice(&phi0), Role::Work);
        let s2 = init("s2", bytemuck::cast_slice(&phi0), Role::Work);
        let cu = init("cu", bytemuck::cast_slice(&f32s(t.cu)), Role::Input);
        let cv = init("cv", bytemuck::cast_slice(&f32s(t.cv)), Role::Input);
        let forbidden = init(
            "forbidden",
            bytemuck::cast_slice(&f32s(t.forbidden)),
            Role::Input,
        );
        let obstacles = init("obstacles", bytemuck::cast_slice(t.obstacles), Role::Input);
        let chunk = (MAX_SNAPSHOT_BYTES / (n * 4)).clamp(1, MAX_CHUNK);
        let align = opened.limits.min_uniform_buffer_offset_alignment as u64;
        let stride = t.record_size.div_ceil(align) * align;
        let records = kit::buffer(
            &device,
            "stages",
            stride * 3 * chunk as u64,
            Role::Uniform,
            false,
        );
        let snapshots = kit::buffer(
            &device,
            "snapshots",
            bytes * chunk as u64,
            Role::Copies,
            false,
        );
        let download = kit::buffer(
            &device,
            "download",
            bytes * chunk as u64,
            Role::Download,
            false,
        );
        let group = |n_in: &wgpu::Buffer, s_in: &wgpu::Buffer, out: &wgpu::Buffer| {
            let whole = wgpu::Buffer::as_entire_binding;
            kit::bind_group(
                &device,
                "levelset",
                &layout,
                vec![
                    kit::range(&records, 0, t.record_size),
                    whole(n_in),
                    whole(s_in),
                    whole(out),
                    whole(&cu),
                    whole(&cv),
                    whole(&forbidden),
                    whole(&obstacles),
                ],
            )
        };
        // As the CPU's `CpuFront::step`: s1 = L(phi, phi), s2 = L(phi, s1), s1 = L(phi, s2),
        // then phi = s1 (a copy: one buffer cannot be read and written in one dispatch).
        let groups = [
            group(&phi, &phi, &s1),
            group(&phi, &s1, &s2),
            group(&phi, &s2, &s1),
        ];
        Ok(LevelSetDevice {
            device,
            queue: opened.queue,
            health: opened.health,
            info: opened.info,
            stage,
            groups,
            s1,
            records,
            stride,
            phi,
            snapshots,
            download,
            chunk,
            nx: t.nx,
            ny: t.ny,
        })
    }

    /// The most steps one [`LevelSetDevice::submit`] takes.
    pub fn chunk(&self) -> usize {
        self.chunk
    }

    /// Bytes between two records in [`LevelSetDevice::submit`]'s `records`.
    pub fn stride(&self) -> u64 {
        self.stride
    }

    /// The adapter's name.
    pub fn adapter_name(&self) -> &str {
        &self.info.name
    }

    /// Runs `count <= chunk` steps in one submission, step `s`'s three stage records at
    /// `records[(3 s + q) stride..]`; hands the fronts after each step (f32, node by node,
    /// one step after another) to `read`.
    pub fn submit(
        &mut self,
        records: &[u8],
        count: usize,
        read: &mut dyn FnMut(&[f32]),
    ) -> Result<(), GpuError> {
        self.health.check()?;
        self.queue.write_buffer(&self.records, 0, records);
        let gx = (self.nx as u32).div_ceil(WORKGROUP);
        let gy = (self.ny as u32).div_ceil(WORKGROUP);
        let node_bytes = (self.nx * self.ny * 4) as u64;
        let used = count as u64 * node_bytes;
        kit::validated(&self.device, || {
            let mut encoder = self.device.create_command_encoder(&Default::default());
            for s in 0..count {
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&self.stage);
                    for (q, g) in self.groups.iter().enumerate() {
                        let offset = ((3 * s + q) as u64 * self.stride) as u32;
                        pass.set_bind_group(0, g, &[offset]);
                        pass.dispatch_workgroups(gx, gy, 1);
                    }
                }
                let at = s as u64 * node_bytes;
                encoder.copy_buffer_to_buffer(&self.s1, 0, &self.phi, 0, node_bytes);
                encoder.copy_buffer_to_buffer(&self.s1, 0, &self.snapshots, at, node_bytes);
            }
            encoder.copy_buffer_to_buffer(&self.snapshots, 0, &self.download, 0, used);
            self.queue.submit([encoder.finish()]);
            kit::read_back(
                &self.device,
                &self.health,
                &self.download,
                used,
                "reading the front back",
                TIMEOUT,
                |view| read(bytemuck::cast_slice::<u8, f32>(view)),
            )
        })?;
        self.health.check()
    }
}
