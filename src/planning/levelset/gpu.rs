//! The level set's stepper on a GPU (MODEL.md §18), in f32: the problem's tables and each
//! step's `Stage` records made here, run by `evaluation::gpu::levelset` (the crate's one
//! GPU layer), the fronts handed to the driver, which watches the goal exactly as it does
//! for the CPU.

use bytemuck::{Pod, Zeroable};

use super::problem::Problem;
use super::stencil::{BAND_NODES, Stage};
use super::{LevelSetError, Stepper};
use crate::evaluation::gpu::levelset::{LevelSetDevice, LevelSetTables};
use crate::evaluation::gpu::{AdapterChoice, GpuError};

pub use crate::evaluation::gpu::levelset::{SOURCE, WORKGROUP};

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
    /// Unused: pads the record to 16 words.
    pub pad: f32,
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
            pad: 0.0,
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

pub struct GpuStepper<'a> {
    problem: &'a Problem,
    device: LevelSetDevice,
    /// The front after each step of the last chunk, in f64 for the driver.
    scratch: Vec<f64>,
    /// The last chunk's fronts as read back (f32), kept between chunks.
    fronts: Vec<f32>,
}

impl<'a> GpuStepper<'a> {
    /// A stepper for `p` from the first front `phi0`, on the best adapter `choice` allows.
    pub fn new(p: &'a Problem, phi0: &[f64], choice: AdapterChoice) -> Result<Self, GpuError> {
        let obstacles = obstacle_table(p);
        let tables = LevelSetTables {
            nx: p.lattice.nx,
            ny: p.lattice.ny,
            phi0,
            cu: &p.cu,
            cv: &p.cv,
            forbidden: &p.forbidden,
            obstacles: &obstacles,
            record_size: std::mem::size_of::<StageRecord>() as u64,
        };
        let device = LevelSetDevice::new(&tables, choice)?;
        let n = p.lattice.nodes();
        Ok(GpuStepper {
            problem: p,
            fronts: Vec::with_capacity(device.chunk() * n),
            device,
            scratch: vec![0.0; n],
        })
    }

    /// Runs `count <= chunk` steps from `t` in one submission; their fronts go to `read`.
    fn submit(
        &mut self,
        t: f64,
        dt: f64,
        count: usize,
        read: &mut dyn FnMut(&[f32]),
    ) -> Result<(), GpuError> {
        let p = self.problem;
        let stride = self.device.stride() as usize;
        let mut bytes = vec![0u8; stride * 3 * count];
        for s in 0..count {
            let stages = Stage::of_step(t + s as f64 * dt, dt);
            for (q, st) in stages.iter().enumerate() {
                let at = (3 * s + q) * stride;
                let r = StageRecord::new(p, st);
                bytes[at..at + std::mem::size_of::<StageRecord>()]
                    .copy_from_slice(bytemuck::bytes_of(&r));
            }
        }
        self.device.submit(&bytes, count, read)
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
            let k = (count - done).min(self.device.chunk());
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
        format!("gpu (f32, {})", self.device.adapter_name())
    }
}
