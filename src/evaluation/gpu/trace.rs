//! One path's points and arrival times as the shader computed them (its `debug` mode): the
//! stage-by-stage view the parity tests compare with the CPU reference.

use super::GpuEvaluator;
use super::dispatch::TIMEOUT;
use super::kit::{self, Role};
use crate::evaluation::{EvalError, check_buffer};

/// One path as the shader computed it, point by point.
#[derive(Debug, Clone)]
pub struct GpuTrace {
    /// Path points, cells, absolute.
    pub points: Vec<[f64; 2]>,
    /// Arrival time at each point, s.
    pub times_s: Vec<f64>,
    /// Each point's depth, metres (all 0 in 2-D).
    pub depths_m: Vec<f64>,
}

impl GpuEvaluator {
    /// Path points, arrival times and depths of one path.
    pub fn trace(&mut self, cps: &[f64]) -> Result<GpuTrace, EvalError> {
        if self.members > 1 {
            // Every member would write the path's one trace.
            return Err(self.not_one_member());
        }
        check_buffer(cps, 1, self.m, self.dims)?;
        self.upload(cps)?;
        let n_points = self.params.n_points as u64;
        let size = n_points * 16;
        let trace = kit::buffer(&self.device, "trace", size, Role::Work, false);
        let download = kit::buffer(&self.device, "trace download", size, Role::Download, false);
        let mut p = self.params;
        p.debug = 1;
        self.queue
            .write_buffer(&self.scene.params, 0, bytemuck::bytes_of(&p));
        let ran = self.run(1, Some(&trace), |_| {});
        self.queue
            .write_buffer(&self.scene.params, 0, bytemuck::bytes_of(&self.params));
        // The trace's bind groups must not serve the next generation.
        self.chunks.clear();
        self.chunks_for = 0;
        ran?;
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&trace, 0, &download, 0, size);
        self.queue.submit([encoder.finish()]);
        let mut raw: Vec<[f32; 4]> = Vec::new();
        kit::read_back(
            &self.device,
            &self.health,
            &download,
            size,
            "reading the trace back",
            TIMEOUT,
            |view| raw = bytemuck::cast_slice(view).to_vec(),
        )?;
        let points = raw
            .iter()
            .map(|q| [q[0] as f64 + self.start[0], q[1] as f64 + self.start[1]])
            .collect();
        Ok(GpuTrace {
            points,
            times_s: raw.iter().map(|q| q[2] as f64).collect(),
            depths_m: raw.iter().map(|q| q[3] as f64).collect(),
        })
    }
}
